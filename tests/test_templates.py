"""docs/exercises.md: the two template missions reproduce the course simulator to numerical
precision.

We have no MATLAB, so this file carries its own literal transcription of the course
simulator's main loop for its example ("template") controller, in plain numpy. It shares no code
with ``hqp`` or ``scenarios``: the bell functions, the regularised pseudo-inverse, the iCAT
pseudo-inverse and ``iCAT_task``, the (reduced) versor lemma, ``CartError``, ``Saturate``, the
rotation matrix, the tool Jacobian assembly, the task references and activations and the
euler-rpy vehicle integration are all written out below, following the course's MATLAB files
(``iCAT_task.m``, ``iCAT_pseudoInverse.m``, ``RegPseudoInverse.m``, ``VersorLemma.m``,
``ReducedVersorLemma.m``, ``CartError.m``, ``Saturate.m``, ``integrate_vehicle.m``/``pqr2rpy``)
as docs/conventions.md, docs/icat.md and docs/tasks.md state them. Only the robot's kinematic
quantities come from
``robots`` (``bJe``, the frames ``vTb``/``vTe``/``vTt``, μ and its Jacobian): the point is to
check the task assembly, iCAT and the integration, not Pinocchio.

The course main loop, per step (``deltat = 0.005``)::

    update transforms, Jacobians, references and activations
    rhop = zeros(13,1); Qp = eye(13);
    [Qp, rhop] = iCAT_task(A.ma, Jma, Qp, rhop, xdot.ma, 1e-6, 1e-4, 10);
    [Qp, rhop] = iCAT_task(A.ha, Jha, Qp, rhop, xdot.ha, 1e-4, 0.01, 10);
    [Qp, rhop] = iCAT_task(A.t,  Jt,  Qp, rhop, xdot.t,  1e-4, 0.01, 10);
    [Qp, rhop] = iCAT_task(eye(13), eye(13), Qp, rhop, zeros(13,1), 1e-4, 0.01, 10);
    q = q + rhop(1:7)*deltat;  p = integrate_vehicle(p, rhop(8:13), deltat);

The project's run of the same scenario (``scenarios.simulator.Simulation`` with ``hqp.ICAT()``)
must give the same η, q and ẏ at every step.
"""

from __future__ import annotations

import math

import hqp.robots as robots
import numpy as np
import pytest

DT = 0.005
ROCK_CENTER = np.array([12.2025, 37.3748, -39.886])
PIPE_CENTER = np.array([-1.94, 10.66, -31.47])
#: Initial joints of docs/robots.md (the same on both vehicles except q2).
Q0 = {
    "robust": [-0.0031, 0.0, 0.0128, -1.2460, 0.0137, 0.0853 - math.pi / 2, 0.0137],
    "dexrov": [-0.0031, 1.2586, 0.0128, -1.2460, 0.0137, 0.0853 - math.pi / 2, 0.0137],
}
#: The course's two example missions (docs/exercises.md): robot, start η, tool goal (position,
#: rpy), s.
TEMPLATES = {
    "robust-template": (
        "robust",
        [8.5, 38.5, -36.0, 0.0, -0.06, 0.5],
        ROCK_CENTER,
        (0.0, math.pi, math.pi / 2),
        10.0,
    ),
    "dexrov-template": (
        "dexrov",
        [-1.9379, 4.3813, -29.8242, 0.0, 0.0, 0.0],
        PIPE_CENTER + 0.6 * np.array([0.0, 0.0, 1.0]),
        (math.pi, 0.0, 0.0),
        15.0,
    ),
}
#: Largest deviation allowed anywhere on the whole run (η in m and rad, q in rad, ẏ in
#: rad/s and m/s); the runs agree to a few ulps (~1e-15) when the formulas are the same.
TOLERANCE = 1e-9


# ------------------------------------------------------------------------------------------------
# The course's helper functions, transcribed
# ------------------------------------------------------------------------------------------------


def increasing_bell(xmin, xmax, ymin, ymax, x):
    """IncreasingBellShapedFunction.m"""
    if x <= xmin:
        return ymin
    if x >= xmax:
        return ymax
    cosarg = (x - xmin) * math.pi / (xmax - xmin) + math.pi
    return (ymax - ymin) * (0.5 * math.cos(cosarg) + 0.5) + ymin


def decreasing_bell(xmin, xmax, ymin, ymax, x):
    """DecreasingBellShapedFunction.m"""
    if x <= xmin:
        return ymax
    if x >= xmax:
        return ymin
    cosarg = (x - xmin) * math.pi / (xmax - xmin)
    return (ymax - ymin) * (0.5 * math.cos(cosarg) + 0.5) + ymin


def reg_pseudo_inverse(X, lam, threshold):
    """RegPseudoInverse.m: [U,S,V] = svd(X); Sinv(i,i) = S(i,i)/(S(i,i)^2 + p(i))."""
    U, S, Vt = np.linalg.svd(X)
    Sinv = np.zeros((X.shape[1], X.shape[0]))
    for i in range(min(X.shape)):
        p = decreasing_bell(0.0, threshold, 0.0, lam, S[i])
        Sinv[i, i] = S[i] / (S[i] ** 2 + p)
    return Vt.T @ Sinv @ U.T


def icat_pseudo_inverse(J, A, Q, lam, threshold, weight):
    """iCAT_pseudoInverse.m"""
    m, n = J.shape
    Rtor = J.T @ (np.eye(m) - A) @ A @ J
    Rctrl = weight * (np.eye(n) - Q).T @ (np.eye(n) - Q)
    JJpinv = reg_pseudo_inverse(J.T @ A.T @ A @ J + Rtor + Rctrl, lam, threshold)
    return JJpinv @ J.T @ A.T @ A


def icat_task(A, J, Qold, rhoold, xdot, lam, threshold, weight):
    """iCAT_task.m"""
    n = J.shape[1]
    JQpinv1 = icat_pseudo_inverse(J @ Qold, A, Qold, lam, threshold, weight)
    JQpinv2 = icat_pseudo_inverse(J @ Qold, A, np.eye(n), lam, threshold, weight)
    Q = Qold @ (np.eye(n) - JQpinv2 @ J @ Qold)
    W = J @ Qold @ JQpinv1
    T = np.eye(n) - Qold @ JQpinv2 @ W @ J
    rho = T @ rhoold + Qold @ JQpinv2 @ W @ xdot
    return Q, rho


def versor_lemma(R1, R2):
    """VersorLemma.m"""
    i1, j1, k1 = R1[:, 0], R1[:, 1], R1[:, 2]
    i2, j2, k2 = R2[:, 0], R2[:, 1], R2[:, 2]
    sigma = np.cross(i1, i2) + np.cross(j1, j2) + np.cross(k1, k2)
    rosintheta = sigma / 2
    sintheta = np.linalg.norm(rosintheta)
    costheta = (i1 @ i2 + j1 @ j2 + k1 @ k2 - 1) / 2
    if sintheta > 0.000001:
        theta = math.atan2(sintheta, costheta)
        return rosintheta * (theta / sintheta)
    if costheta > 0:
        return np.zeros(3)
    h = R1 + R2
    norms = [np.linalg.norm(h[:, c]) for c in range(3)]
    t1, t2, t3 = norms
    if t2 > t1:
        v = h[:, 1] if t2 > t3 else h[:, 2]
    else:
        v = h[:, 2] if t3 > t1 else h[:, 0]
    return v * (math.pi / np.linalg.norm(v)) if np.linalg.norm(v) != 0 else np.zeros(3)


def reduced_versor_lemma(a, b):
    """ReducedVersorLemma.m"""
    vsinth = np.cross(a, b)
    costh = a @ b
    sinth = np.linalg.norm(vsinth)
    if sinth > 0.00000000001:
        theta = math.atan2(sinth, costh)
        return vsinth * (theta / sinth)
    return np.zeros(3)


def cart_error(T1, T2):
    """CartError.m: [ang, lin] = (−VersorLemma(R1, R2), p1 − p2)."""
    return -versor_lemma(T1[:3, :3], T2[:3, :3]), T1[:3, 3] - T2[:3, 3]


def saturate(x, xmax):
    """Saturate.m"""
    peak = max(abs(v) for v in x)
    return x / peak * xmax if peak > xmax else x


def rotation(roll, pitch, yaw):
    """rotation.m: Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def integrate_vehicle(p, v_v, deltat):
    """integrate_vehicle.m with pqr2rpy (docs/conventions.md, euler-rpy)."""
    wRv = rotation(p[3], p[4], p[5])
    w_v = wRv @ v_v[:3]
    phi, theta = p[3], p[4]
    wx, wy, wz = v_v[3:]
    rpydot = np.array(
        [
            wx + math.tan(theta) * math.sin(phi) * wy + math.tan(theta) * math.cos(phi) * wz,
            math.cos(phi) * wy - math.sin(phi) * wz,
            (math.sin(phi) * wy + math.cos(phi) * wz) / math.cos(theta),
        ]
    )
    return p + np.concatenate([w_v, rpydot]) * deltat


# ------------------------------------------------------------------------------------------------
# The course main loop for the template controller
# ------------------------------------------------------------------------------------------------


def course_template_run(robot: str, p0, goal_position, goal_rpy, n_steps: int):
    """η, q and ẏ = [q̇; v; ω] logged at every step (state before the step, command at it)."""
    model = robots.load(robot)
    wTg = np.eye(4)
    wTg[:3, :3] = rotation(*goal_rpy)
    wTg[:3, 3] = goal_position
    p = np.array(p0, dtype=float)
    q = np.array(Q0[robot], dtype=float)
    log = {"eta": [], "q": [], "ydot": []}
    for _ in range(n_steps):
        # UpdateTransforms
        kin = model.kinematics(p, q)
        wRv = rotation(p[3], p[4], p[5])
        wTv = np.eye(4)
        wTv[:3, :3] = wRv
        wTv[:3, 3] = p[:3]
        vTw = np.eye(4)
        vTw[:3, :3] = wRv.T
        vTw[:3, 3] = -wRv.T @ p[:3]
        vTb, vTe, vTt = kin.vTb, kin.vTe, kin.vTt
        vTg = vTw @ wTg
        eTt = np.linalg.solve(vTe, vTt)

        # ComputeJacobians
        bJe = kin.bJe
        Ste = np.block(
            [[np.eye(3), np.zeros((3, 3))], [-skew(vTe[:3, :3] @ eTt[:3, 3]), np.eye(3)]]
        )
        vRb = vTb[:3, :3]
        Jt_a = Ste @ np.block([[vRb, np.zeros((3, 3))], [np.zeros((3, 3)), vRb]]) @ bJe
        Jt_v = np.block([[np.zeros((3, 3)), np.eye(3)], [np.eye(3), -skew(vTt[:3, 3])]])
        Jt = np.hstack([Jt_a, Jt_v])

        mu = kin.manipulability
        Jma = np.asarray(kin.manipulability_jacobian, dtype=float).reshape(1, 13)

        v_kw = wRv.T @ np.array([0.0, 0.0, 1.0])
        rho_ha = reduced_versor_lemma(v_kw, np.array([0.0, 0.0, 1.0]))
        norm_ha = np.linalg.norm(rho_ha)
        n_ha = rho_ha / norm_ha if norm_ha > 0 else np.zeros(3)
        Jha = np.concatenate([np.zeros(10), n_ha]).reshape(1, 13)

        # ComputeTaskReferences
        xdot_ma = np.array([0.1 * (0.12 - mu)])
        xdot_ha = np.array([0.1 * (0.0 - norm_ha)])
        ang, lin = cart_error(vTg, vTt)
        xdot_t = 0.2 * np.concatenate([ang, lin])
        xdot_t[:3] = saturate(xdot_t[:3], 0.2)
        xdot_t[3:] = saturate(xdot_t[3:], 0.2)

        # ComputeActivationFunctions
        A_ma = np.array([[decreasing_bell(0.02, 0.05, 0.0, 1.0, mu)]])
        A_ha = np.array([[increasing_bell(0.025, 0.1, 0.0, 1.0, norm_ha)]])
        A_t = np.eye(6)

        # main loop: the TPIK
        rhop = np.zeros(13)
        Qp = np.eye(13)
        Qp, rhop = icat_task(A_ma, Jma, Qp, rhop, xdot_ma, 0.000001, 0.0001, 10)
        Qp, rhop = icat_task(A_ha, Jha, Qp, rhop, xdot_ha, 0.0001, 0.01, 10)
        Qp, rhop = icat_task(A_t, Jt, Qp, rhop, xdot_t, 0.0001, 0.01, 10)
        Qp, rhop = icat_task(np.eye(13), np.eye(13), Qp, rhop, np.zeros(13), 0.0001, 0.01, 10)

        log["eta"].append(p.copy())
        log["q"].append(q.copy())
        log["ydot"].append(rhop.copy())
        # integrate
        q = q + rhop[:7] * DT
        p = integrate_vehicle(p, rhop[7:], DT)
    return {k: np.array(v) for k, v in log.items()}


# ------------------------------------------------------------------------------------------------
# The project's run
# ------------------------------------------------------------------------------------------------


def project_run(name: str, duration: float | None):
    from hqp.scenarios import spec
    from hqp.scenarios.simulator import Simulation

    import hqp

    if name not in spec.scenario_names():
        pytest.skip(f"scenario {name!r} is not shipped yet")
    scenario = spec.load(name)
    traj = Simulation(scenario, hqp.ICAT()).run(duration)
    return scenario, traj


def _columns(traj, names):
    return np.column_stack([traj.columns[n] for n in names])


ETA_COLUMNS = ["x", "y", "z", "roll", "pitch", "yaw"]
Q_COLUMNS = [f"q{i}" for i in range(1, 8)]
YDOT_COLUMNS = [f"qdot{i}" for i in range(1, 8)] + ["vx", "vy", "vz", "wx", "wy", "wz"]

_RUNS: dict = {}


def _runs(name):
    """Both full runs of a template (cached: two tests read them)."""
    if name not in _RUNS:
        robot, eta0, goal, rpy, duration = TEMPLATES[name]
        scenario, traj = project_run(name, None)
        ref = course_template_run(robot, eta0, goal, rpy, int(round(duration / DT)))
        _RUNS[name] = (scenario, traj, ref)
    return _RUNS[name]


@pytest.mark.parametrize("name", sorted(TEMPLATES))
def test_template_scenario_is_the_course_mission(name):
    """The scenario file states the course's mission: robot, start, duration, one action."""
    from hqp.scenarios import spec

    if name not in spec.scenario_names():
        pytest.skip(f"scenario {name!r} is not shipped yet")
    robot, eta0, goal, rpy, duration = TEMPLATES[name]
    sc = spec.load(name)
    assert sc.robot == robot
    np.testing.assert_allclose(sc.eta0, eta0, atol=1e-12)
    assert sc.duration == pytest.approx(duration)
    assert sc.integration == "euler-rpy" and sc.coordination is None
    assert len(sc.actions) == 1
    kinds = [sc.tasks[n][0] for level in sc.hierarchy for n in level]
    assert kinds == ["manipulability", "horizontal_attitude", "tool_position"]


@pytest.mark.parametrize("name", sorted(TEMPLATES))
def test_template_reproduces_the_course_simulator(name):
    """η, q and ẏ at every step of the whole mission (10 s / 15 s) agree to TOLERANCE."""
    scenario, traj, ref = _runs(name)
    n = ref["eta"].shape[0]
    assert traj.columns["t"].size == n, "the project's run stopped early"
    for label, cols, key in (
        ("eta", ETA_COLUMNS, "eta"),
        ("q", Q_COLUMNS, "q"),
        ("ydot", YDOT_COLUMNS, "ydot"),
    ):
        ours = _columns(traj, cols)
        deviation = np.abs(ours - ref[key])
        worst = np.unravel_index(np.argmax(deviation), deviation.shape)
        assert deviation.max() < TOLERANCE, (
            f"{name}: {label} deviates by {deviation.max():.3e} at step {worst[0]} "
            f"({cols[worst[1]]})"
        )
    # the comparison is not vacuous: the mission moves the vehicle and the arm
    assert np.ptp(ref["eta"][:, :3], axis=0).max() > 0.05
    assert np.ptp(ref["q"], axis=0).max() > 0.01


def test_tool_jacobian_matches_the_spec_assembly():
    """The model's tool Jacobian equals docs/tasks.md's assembly from bJe (the one used above)."""
    model = robots.load("dexrov")
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = np.array(Q0["dexrov"]) + rng.uniform(-0.5, 0.5, 7)
        kin = model.kinematics([1.0, 2.0, -30.0, 0.1, -0.05, 0.7], q)
        vRb, vTe, vTt = kin.vTb[:3, :3], kin.vTe, kin.vTt
        eTt = np.linalg.solve(vTe, vTt)
        Ste = np.block(
            [[np.eye(3), np.zeros((3, 3))], [-skew(vTe[:3, :3] @ eTt[:3, 3]), np.eye(3)]]
        )
        Ja = Ste @ np.kron(np.eye(2), vRb) @ kin.bJe
        Jv = np.block([[np.zeros((3, 3)), np.eye(3)], [np.eye(3), -skew(vTt[:3, 3])]])
        np.testing.assert_allclose(kin.tool_jacobian, np.hstack([Ja, Jv]), atol=1e-12)


@pytest.mark.parametrize("name", sorted(TEMPLATES))
def test_template_meets_its_criteria(name):
    """The template's own criteria hold for the iCAT run (evaluated on the full mission)."""
    scenario, traj, _ = _runs(name)
    failed = [r for r in (c.evaluate(traj) for c in scenario.criteria) if not r["passed"]]
    assert not failed, failed
