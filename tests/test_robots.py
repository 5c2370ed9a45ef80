"""Requirements of the robot models (docs/conventions.md, docs/robots.md, docs/tasks.md): URDFs,
forward kinematics, Jacobians,
integration and input errors.

Jacobians are checked against central finite differences of the forward maps, step
``EPS = 1e-6``: truncation error ~EPS² and round-off ~1e-16/EPS, both well below ``TOL = 1e-6``.
The vehicle is moved along its body twist (``wTv · exp(ε·[v; ω])``) and rotations are compared
through the log of the relative rotation.
"""

from __future__ import annotations

import math

import hqp.robots as robots
import numpy as np
import pinocchio as pin
import pytest
from hqp.robots.generate import generated_files

from hqp.errors import ConfigurationError, HqpError, NonFiniteError, ShapeError

EPS = 1e-6
TOL = 1e-6
ROBOTS = ["robust", "dexrov"]
OTHER_ARMS = ["panda", "xarm7"]


# ---------------------------------------------------------------------------------------------
# helpers


@pytest.fixture(scope="module")
def models():
    cache = {}

    def get(name: str, arm: str = "maris") -> robots.UVMSModel:
        if (name, arm) not in cache:
            cache[name, arm] = robots.load(name, arm=arm)
        return cache[name, arm]

    return get


def random_states(model: robots.UVMSModel, count: int, seed: int):
    """Random (η, q): positions near the rock, tilts up to 0.6 rad, joints inside the limits
    with a margin, kept away from arm singularities (σ_min(bJe) > 1e-2)."""
    rng = np.random.default_rng(seed)
    states = []
    while len(states) < count:
        eta = np.concatenate(
            [
                robots.ROCK_CENTER + rng.uniform(-3, 3, 3),
                rng.uniform(-0.6, 0.6, 2),
                [rng.uniform(-3, 3)],
            ]
        )
        lo, hi = model.jlmin, model.jlmax
        margin = 0.1 * (hi - lo)
        q = rng.uniform(lo + margin, hi - margin)
        if np.linalg.svd(model.kinematics(eta, q).bJe, compute_uv=False).min() > 1e-2:
            states.append((eta, q))
    return states


def flow(eta, q, ydot, t):
    """State after moving for time ``t`` with the constant command ``ydot`` *exactly*:
    ``q + t·q̇`` and ``wTv · exp(t·[v; ω])`` (body twist)."""
    n = q.shape[0]
    M = pin.SE3(robots.pose_from_eta(eta)) * pin.exp6(pin.Motion(t * ydot[n:]))
    eta_new = np.concatenate([M.translation, robots.matrix_to_rpy(M.rotation)])
    return eta_new, q + t * ydot[:n]


def twist_fd(T_plus: np.ndarray, T_minus: np.ndarray, eps: float) -> np.ndarray:
    """Central-difference twist ``[ω; v]`` (expressed in the frame of the poses' parent)."""
    omega = pin.log3(T_plus[:3, :3] @ T_minus[:3, :3].T) / (2 * eps)
    return np.concatenate([omega, (T_plus[:3, 3] - T_minus[:3, 3]) / (2 * eps)])


def fd_columns(model, eta, q, measure, eps=EPS):
    """Columns ``d measure / d ẏ_i`` for every unit command (measure(kin_plus, kin_minus))."""
    cols = []
    for i in range(model.nv):
        e = np.zeros(model.nv)
        e[i] = 1.0
        kp = model.kinematics(*flow(eta, q, e, eps))
        km = model.kinematics(*flow(eta, q, e, -eps))
        cols.append(measure(kp, km))
    return np.column_stack(cols)


def check_all_jacobians(model, eta, q):
    """Every Jacobian of ``model.kinematics(eta, q)`` against finite differences."""
    kin = model.kinematics(eta, q)
    n = model.n_arm
    wRv = kin.wRv

    def tool(kp, km):  # world tool twist, re-expressed in <v>
        tw = twist_fd(kp.wTt, km.wTt, EPS)
        return np.concatenate([wRv.T @ tw[:3], wRv.T @ tw[3:]])

    tool_fd = fd_columns(model, eta, q, tool)
    np.testing.assert_allclose(kin.tool_jacobian, tool_fd, rtol=0, atol=TOL)

    veh_fd = fd_columns(model, eta, q, lambda kp, km: twist_fd(kp.wTv, km.wTv, EPS))
    np.testing.assert_allclose(kin.vehicle_angular_jacobian, veh_fd[:3], rtol=0, atol=TOL)
    np.testing.assert_allclose(kin.vehicle_linear_jacobian, veh_fd[3:], rtol=0, atol=TOL)
    np.testing.assert_allclose(kin.altitude_jacobian, veh_fd[5:6], rtol=0, atol=TOL)

    mu_fd = fd_columns(
        model, eta, q, lambda kp, km: [(kp.manipulability - km.manipulability) / (2 * EPS)]
    )
    np.testing.assert_allclose(kin.manipulability_jacobian, mu_fd, rtol=0, atol=TOL)

    # arm-only maps: bJe (flange twist in <b>) and its derivative
    for k in range(n):
        dq = np.zeros(n)
        dq[k] = EPS
        kp, km = model.kinematics(eta, q + dq), model.kinematics(eta, q - dq)
        np.testing.assert_allclose(kin.bJe[:, k], twist_fd(kp.bTe, km.bTe, EPS), rtol=0, atol=TOL)
        np.testing.assert_allclose(kin.dbJe_dq[k], (kp.bJe - km.bJe) / (2 * EPS), rtol=0, atol=TOL)


# ---------------------------------------------------------------------------------------------
# URDFs and model data


def test_shipped_urdfs_are_the_generated_ones():
    for name, text in generated_files().items():
        assert (robots.URDF_DIR / name).read_text(encoding="utf-8") == text, name


def test_maris_urdf_matches_dh_table():
    model = pin.buildModelFromUrdf(str(robots.URDF_DIR / "maris.urdf"))
    data = model.createData()
    fid = model.getFrameId("flange")
    rng = np.random.default_rng(1)
    for q in [np.zeros(7), *rng.uniform(-2, 0, (5, 7))]:
        pin.framesForwardKinematics(model, data, q)
        np.testing.assert_allclose(
            data.oMf[fid].homogeneous, robots.dh_forward(robots.MARIS_DH, q), atol=1e-12
        )
    np.testing.assert_array_equal(model.lowerPositionLimit, robots.MARIS_JLMIN)
    np.testing.assert_array_equal(model.upperPositionLimit, robots.MARIS_JLMAX)
    tool = model.frames[model.getFrameId("tool")]
    assert tool.parentJoint == model.frames[fid].parentJoint


def test_dh_to_urdf_builds_any_chain():
    rows = [robots.DHRow(0.1, 0.2, 0.3), robots.DHRow(0.0, 0.5, -1.0), robots.DHRow(0.3, 0.0, 0.0)]
    text = robots.dh_to_urdf(rows, [-1] * 3, [1] * 3, name="three")
    model = pin.buildModelFromXML(text)
    data = model.createData()
    q = np.array([0.4, -0.7, 0.9])
    pin.framesForwardKinematics(model, data, q)
    np.testing.assert_allclose(
        data.oMf[model.getFrameId("flange")].homogeneous, robots.dh_forward(rows, q), atol=1e-12
    )


@pytest.mark.parametrize("name", ROBOTS)
def test_model_carries_spec_numbers(models, name):
    model = models(name)
    spec = robots.VEHICLES[name]
    assert (model.name, model.n_arm, model.nv) == (name, 7, 13)
    np.testing.assert_array_equal(model.jlmin, [-2.9, -1.6, -2.9, -2.95, -2.9, -1.65, -2.8])
    np.testing.assert_array_equal(model.jlmax, [2.9, 1.65, 2.9, 0.01, 2.9, 1.25, 2.8])
    np.testing.assert_array_equal(model.q_pref, [-0.0031, 1.2586, 0.0128, -1.2460])
    q2 = 0.0 if name == "robust" else 1.2586
    np.testing.assert_allclose(
        model.q0, [-0.0031, q2, 0.0128, -1.2460, 0.0137, 0.0853 - math.pi / 2, 0.0137], atol=0
    )
    rotation = robots.rot(0, 0, math.pi) if name == "robust" else robots.rot(math.pi, 0, math.pi)
    np.testing.assert_allclose(model.vTb[:3, :3], rotation, atol=1e-15)
    np.testing.assert_allclose(model.vTb[:3, 3], spec.vTb[:3, 3], atol=1e-15)
    np.testing.assert_array_equal(model.eTt, np.eye(4))
    assert model.has_altitude_sensor == (name == "robust")


# ---------------------------------------------------------------------------------------------
# forward kinematics check values (docs/robots.md)


@pytest.mark.parametrize("name", ROBOTS)
def test_flange_at_zero_configuration_matches_spec(models, name):
    kin = models(name).kinematics(np.zeros(6), np.zeros(7))
    expected = np.eye(4)
    expected[:3, 3] = [-0.1455, 0.0, 1.2665]
    np.testing.assert_allclose(kin.bTe, expected, atol=1e-12)


@pytest.mark.parametrize(
    ("name", "position", "mu"),
    [("robust", (1.4461, 0.0076, 0.3075), 0.1166), ("dexrov", (-0.0729, -0.0102, -1.4168), 0.1541)],
)
def test_initial_flange_and_manipulability_match_spec(models, name, position, mu):
    model = models(name)
    kin = model.kinematics([10.5, 35.5, -36, 0.1, -0.2, 1.0], model.q0)  # any vehicle pose
    np.testing.assert_allclose(kin.vTe[:3, 3], position, atol=1e-4)
    assert kin.manipulability == pytest.approx(mu, abs=1e-4)
    np.testing.assert_allclose(kin.vTe, kin.vTb @ kin.bTe, atol=1e-14)
    np.testing.assert_allclose(kin.vTt, kin.vTe, atol=1e-14)  # eTt = I
    np.testing.assert_allclose(kin.wTt, kin.wTv @ kin.vTt, atol=1e-14)
    np.testing.assert_allclose(kin.wTv, robots.pose_from_eta(kin.eta), atol=0)


def test_world_poses_agree_with_pinocchio_world_configuration(models):
    model = models("robust")
    eta, q = np.array([12.0, 37.0, -38.0, 0.2, -0.3, 2.0]), model.q0
    data = model.pin_model.createData()
    pin.framesForwardKinematics(model.pin_model, data, model.pinocchio_configuration(eta, q))
    kin = model.kinematics(eta, q)
    np.testing.assert_allclose(
        data.oMf[model.pin_model.getFrameId("tool")].homogeneous, kin.wTt, atol=1e-12
    )
    np.testing.assert_allclose(
        data.oMf[model.pin_model.getFrameId("vehicle")].homogeneous, kin.wTv, atol=1e-12
    )


# ---------------------------------------------------------------------------------------------
# Jacobians vs finite differences


@pytest.mark.parametrize("name", ROBOTS)
def test_every_jacobian_matches_finite_differences(models, name):
    model = models(name)
    states = [
        (np.array([12.0, 37.0, -38.0, 0.0, -0.06, 0.5]), model.q0),
        *random_states(model, 4, seed=7),
    ]
    for eta, q in states:
        check_all_jacobians(model, eta, q)


@pytest.mark.parametrize("arm", OTHER_ARMS)
def test_generic_arm_mounted_on_vehicle_has_consistent_jacobians(models, arm):
    model = models("robust", arm)
    assert model.nv == 6 + model.n_arm == 13
    assert model.q_pref is None
    assert np.all(model.jlmin <= model.q0) and np.all(model.q0 <= model.jlmax)
    np.testing.assert_allclose(model.vTb, robots.VEHICLES["robust"].vTb, atol=1e-15)
    for eta, q in random_states(model, 2, seed=3):
        check_all_jacobians(model, eta, q)


def test_generic_builder_mounts_any_arm_on_dexrov(models):
    model = models("dexrov", "panda")
    kin = model.kinematics(np.zeros(6), model.q0)
    np.testing.assert_allclose(kin.vTb, robots.VEHICLES["dexrov"].vTb, atol=1e-15)
    assert model.pin_model.existFrame("panda_link0") and model.pin_model.existFrame("tool")
    assert not model.pin_model.existJointName("panda_finger_joint1")  # fingers locked


def test_builder_with_maris_equals_shipped_uvms_urdf(models):
    shipped = models("robust")
    built = robots.load("robust", arm=robots.ARMS["maris"])  # through build_uvms/appendModel
    for eta, q in random_states(shipped, 3, seed=11):
        a, b = shipped.kinematics(eta, q), built.kinematics(eta, q)
        for attr in ("wTt", "bTe", "bJe", "tool_jacobian", "dbJe_dq"):
            np.testing.assert_allclose(getattr(a, attr), getattr(b, attr), atol=1e-12)


def test_tool_jacobian_is_the_spec_composition_with_a_tool_offset():
    eTt = robots.homogeneous(robots.rot(0.3, -0.2, 0.9), [0.05, -0.02, 0.15])
    model = robots.load("robust", eTt=eTt)
    eta, q = random_states(model, 1, seed=5)[0]
    kin = model.kinematics(eta, q)
    np.testing.assert_allclose(kin.vTt, kin.vTe @ eTt, atol=1e-14)
    vRb, vRe = kin.vTb[:3, :3], kin.vTe[:3, :3]
    S_te = np.block([[np.eye(3), np.zeros((3, 3))], [-robots.skew(vRe @ eTt[:3, 3]), np.eye(3)]])
    arm = S_te @ np.kron(np.eye(2), vRb) @ kin.bJe
    vehicle = np.block([[np.zeros((3, 3)), np.eye(3)], [np.eye(3), -robots.skew(kin.vTt[:3, 3])]])
    np.testing.assert_allclose(kin.tool_jacobian, np.hstack([arm, vehicle]), atol=1e-14)
    check_all_jacobians(model, eta, q)
    plain = robots.load("robust").kinematics(eta, q)  # the offset does not leak into other loads
    np.testing.assert_array_equal(plain.vTt, plain.vTe)


def test_manipulability_jacobian_is_the_spec_formula(models):
    model = models("dexrov")
    kin = model.kinematics(np.zeros(6), model.q0)
    U, s, Vt = np.linalg.svd(kin.bJe, full_matrices=False)
    pinv = Vt.T @ np.diag(1 / s) @ U.T  # far from singular: the regularisation is inactive
    expected = [kin.manipulability * np.trace(kin.dbJe_dq[k] @ pinv) for k in range(7)]
    np.testing.assert_allclose(kin.manipulability_jacobian[0, :7], expected, atol=1e-14)
    np.testing.assert_array_equal(kin.manipulability_jacobian[0, 7:], 0.0)


def test_regularized_pinv_damps_only_below_threshold():
    M = np.diag([1.0, 1e-5, 0.0])
    P = robots.regularized_pinv(M)
    assert P[0, 0] == 1.0 and P[2, 2] == 0.0
    p = 1e-4 * (0.5 * math.cos(math.pi * 1e-5 / 1e-4) + 0.5)
    assert P[1, 1] == pytest.approx(1e-5 / (1e-10 + p), rel=1e-12)


# ---------------------------------------------------------------------------------------------
# laziness and independence of kinematics objects


def test_hessian_quantities_are_lazy_and_cached(models):
    model = models("robust")
    kin = model.kinematics(np.zeros(6), model.q0)
    assert "dbJe_dq" not in vars(kin) and "manipulability_jacobian" not in vars(kin)
    first = kin.dbJe_dq
    assert kin.dbJe_dq is first and "dbJe_dq" in vars(kin)


def test_kinematics_objects_do_not_share_state(models):
    model = models("robust")
    (eta1, q1), (eta2, q2) = random_states(model, 2, seed=21)
    k1 = model.kinematics(eta1, q1)
    vTe1, J1 = k1.vTe.copy(), k1.tool_jacobian.copy()
    _ = model.kinematics(eta2, q2).dbJe_dq  # overwrites the model's pinocchio data
    fresh = model.kinematics(eta1, q1)
    np.testing.assert_array_equal(k1.vTe, vTe1)
    np.testing.assert_array_equal(k1.tool_jacobian, J1)
    np.testing.assert_allclose(k1.dbJe_dq, fresh.dbJe_dq, atol=1e-15)  # lazy part recomputed for q1


# ---------------------------------------------------------------------------------------------
# integration (docs/conventions.md)


def test_euler_rpy_step_matches_hand_computation(models):
    model = models("robust")
    eta = np.array([1.0, 2.0, -3.0, 0.1, -0.2, 0.3])
    q = np.linspace(-0.3, 0.3, 7)
    ydot = np.concatenate([np.arange(1, 8) * 0.1, [0.5, -0.2, 0.1], [0.05, 0.1, -0.2]])
    dt = 0.005
    eta_new, q_new = model.integrate(eta, q, ydot, dt)
    phi, th, psi = eta[3:]
    Rx = np.array(
        [[1, 0, 0], [0, math.cos(phi), -math.sin(phi)], [0, math.sin(phi), math.cos(phi)]]
    )
    Ry = np.array([[math.cos(th), 0, math.sin(th)], [0, 1, 0], [-math.sin(th), 0, math.cos(th)]])
    Rz = np.array(
        [[math.cos(psi), -math.sin(psi), 0], [math.sin(psi), math.cos(psi), 0], [0, 0, 1]]
    )
    wx, wy, wz = ydot[10:]
    rates = [
        wx + math.tan(th) * math.sin(phi) * wy + math.tan(th) * math.cos(phi) * wz,
        math.cos(phi) * wy - math.sin(phi) * wz,
        (math.sin(phi) * wy + math.cos(phi) * wz) / math.cos(th),
    ]
    np.testing.assert_allclose(q_new, q + ydot[:7] * dt, atol=1e-15)
    np.testing.assert_allclose(eta_new[:3], eta[:3] + Rz @ Ry @ Rx @ ydot[7:10] * dt, atol=1e-15)
    np.testing.assert_allclose(eta_new[3:], eta[3:] + np.array(rates) * dt, atol=1e-15)


def test_euler_rpy_constant_yaw_rate_follows_the_discrete_circle(models):
    model = models("robust")
    v, r, dt, steps = 0.4, 0.2, 0.005, 2000
    eta, q = np.array([0.0, 0.0, -30.0, 0.0, 0.0, 0.3]), np.zeros(7)
    ydot = np.zeros(13)
    ydot[7], ydot[12] = v, r
    for _ in range(steps):
        eta, q = model.integrate(eta, q, ydot, dt)
    # hand computation: p_N = v·dt·Σ_k e^{i(ψ0 + k r dt)} (yaw exact, position a geometric sum)
    a = r * dt
    s = v * dt * np.exp(1j * 0.3) * (1 - np.exp(1j * steps * a)) / (1 - np.exp(1j * a))
    np.testing.assert_allclose(eta, [s.real, s.imag, -30.0, 0.0, 0.0, 0.3 + steps * a], atol=1e-10)


def test_se3_integration_keeps_a_valid_rotation_over_1e5_steps(models):
    model = models("robust")
    eta0, q0 = np.array([1.0, -2.0, -35.0, 0.1, 0.05, 0.0]), model.q0
    ydot = np.concatenate([np.full(7, 1e-3), [0.3, 0.1, -0.05], [0.02, -0.01, 0.3]])
    dt, steps = 0.005, 100_000
    eta, q = eta0, q0
    for _ in range(steps):
        eta, q = model.integrate(eta, q, ydot, dt, method="se3")
    R = robots.rot(*eta[3:])
    assert np.abs(R.T @ R - np.eye(3)).max() < 1e-9 and abs(np.linalg.det(R) - 1) < 1e-9
    # exact for a constant body twist: wTv(T) = wTv(0)·exp(T·[v; ω])
    exact = pin.SE3(robots.pose_from_eta(eta0)) * pin.exp6(pin.Motion(steps * dt * ydot[7:]))
    np.testing.assert_allclose(robots.pose_from_eta(eta), exact.homogeneous, atol=1e-8)
    np.testing.assert_allclose(q, q0 + steps * dt * ydot[:7], atol=1e-9)
    assert eta[5] > 2 * math.pi  # yaw unwrapped: 500 s at ≈0.3 rad/s keeps growing


def test_se3_and_euler_rpy_agree_to_second_order(models):
    model = models("dexrov")
    eta, q = np.array([0.0, 0.0, -30.0, 0.2, -0.3, 1.0]), model.q0
    ydot = np.concatenate([np.zeros(7), [0.2, -0.1, 0.3], [0.1, 0.2, -0.3]])
    a, _ = model.integrate(eta, q, ydot, 1e-4)
    b, _ = model.integrate(eta, q, ydot, 1e-4, method="se3")
    np.testing.assert_allclose(a, b, atol=1e-8)


# ---------------------------------------------------------------------------------------------
# errors


def test_unknown_names_raise_unknown_robot_error():
    with pytest.raises(robots.UnknownRobotError) as err:
        robots.load("nautilus")
    assert isinstance(err.value, HqpError) and isinstance(err.value, KeyError)
    assert "robust" in str(err.value)
    with pytest.raises(robots.UnknownRobotError):
        robots.load("robust", arm="canadarm")


def test_bad_state_inputs_raise_hqp_errors(models):
    model = models("robust")
    with pytest.raises(ShapeError):
        model.kinematics(np.zeros(5), model.q0)
    with pytest.raises(ShapeError):
        model.kinematics(np.zeros(6), np.zeros(6))
    with pytest.raises(NonFiniteError):
        model.kinematics([0, 0, np.nan, 0, 0, 0], model.q0)
    with pytest.raises(ShapeError):
        model.integrate(np.zeros(6), model.q0, np.zeros(12), 0.005)
    with pytest.raises(NonFiniteError):
        model.integrate(np.zeros(6), model.q0, np.full(13, np.inf), 0.005)
    with pytest.raises(ConfigurationError):
        model.integrate(np.zeros(6), model.q0, np.zeros(13), 0.005, method="rk4")
    with pytest.raises(ConfigurationError):
        model.integrate(np.zeros(6), model.q0, np.zeros(13), 0.0)
    with pytest.raises(ConfigurationError):
        robots.load("robust", eTt=np.diag([1.0, 1.0, -1.0, 1.0]))  # not a rotation
