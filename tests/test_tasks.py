"""UVMS task catalogue: every task Jacobian against central finite differences of its variable.

The state moves along ``ẏ`` for ±h: joints ``q ± h q̇``, vehicle ``wTv · exp(±h [v; ω])`` (a body
twist, since ``v, ω`` are expressed in ``<v>``).
"""

import hqp.robots as robots
import numpy as np
import pinocchio as pin
import pytest
from hqp.scenarios import tasks as T

from hqp.rotations import reduced_versor_lemma

H = 1e-6
RNG = np.random.default_rng(7)
ROCK = np.array([12.2025, 37.3748, -39.886])


def _move(model, eta, q, ydot, h):
    n = model.n_arm
    wTv = pin.SE3(robots.pose_from_eta(eta))
    moved = wTv * pin.exp6(pin.Motion(h * ydot[n : n + 3], h * ydot[n + 3 :]))
    eta2 = np.concatenate([moved.translation, robots.matrix_to_rpy(moved.rotation)])
    return eta2, q + h * ydot[:n]


def _ctx(model, eta, q):
    return T.Context(t=0.0, kin=model.kinematics(eta, q), model=model, altitude=5.0)


def _fd(model, eta, q, ydot, variable):
    plus = variable(_ctx(model, *_move(model, eta, q, ydot, H)))
    minus = variable(_ctx(model, *_move(model, eta, q, ydot, -H)))
    return (plus - minus) / (2 * H)


def _random_state(model):
    eta = np.array([10.0, 36.0, -37.0, *RNG.uniform(-0.3, 0.3, 2), RNG.uniform(-np.pi, np.pi)])
    q = model.q0 + RNG.uniform(-0.3, 0.3, model.n_arm)
    return eta, q


def _tilt(ctx):
    return np.linalg.norm(reduced_versor_lemma(ctx.kin.wRv.T @ T.E_Z, T.E_Z))


def _alignment(ctx):
    d = T.P_HORIZONTAL @ (ROCK - ctx.kin.wTv[:3, 3])
    return np.arccos(np.clip(ctx.kin.wRv[:, 0] @ d / np.linalg.norm(d), -1, 1))


def _distance(ctx):
    return np.linalg.norm(T.P_HORIZONTAL @ (ROCK - ctx.kin.wTv[:3, 3]))


CASES = {
    "manipulability": (T.Manipulability, {}, lambda c: c.kin.manipulability),
    "horizontal_attitude": (T.HorizontalAttitude, {}, _tilt),
    "alignment_to_target": (T.AlignmentToTarget, {"target": ROCK.tolist()}, _alignment),
    "distance_to_target": (T.DistanceToTarget, {"target": ROCK.tolist()}, _distance),
    "minimum_altitude": (T.MinimumAltitude, {}, lambda c: c.kin.wTv[2, 3]),
    "altitude": (T.Altitude, {}, lambda c: c.kin.wTv[2, 3]),
    "vehicle_position": (
        T.VehiclePosition,
        {"components": "linear"},
        lambda c: c.kin.wTv[:3, 3],
    ),
    "joint_limits": (T.JointLimits, {}, lambda c: c.kin.q),
    "preferred_arm_shape": (T.PreferredArmShape, {}, lambda c: c.kin.q[:4]),
}


@pytest.mark.parametrize("robot", ["robust", "dexrov"])
@pytest.mark.parametrize("name", sorted(CASES))
def test_task_jacobian_matches_finite_differences(robot, name):
    model = robots.load(robot)
    cls, params, variable = CASES[name]
    task = cls(name, model.nv, **params)
    for _ in range(5):
        eta, q = _random_state(model)
        ydot = RNG.normal(size=model.nv)
        rows, _ = task.evaluate(_ctx(model, eta, q))
        np.testing.assert_allclose(
            rows.J @ ydot, np.atleast_1d(_fd(model, eta, q, ydot, variable)), atol=1e-6, rtol=1e-6
        )


def test_vehicle_angular_rows_give_the_world_angular_velocity():
    model = robots.load("robust")
    task = T.VehiclePosition("vp", model.nv, components="angular")
    eta, q = _random_state(model)
    ydot = RNG.normal(size=model.nv)
    R0 = model.kinematics(eta, q).wRv
    R1 = model.kinematics(*_move(model, eta, q, ydot, H)).wRv
    omega_world = pin.log3(R1 @ R0.T) / H
    rows, _ = task.evaluate(_ctx(model, eta, q))
    np.testing.assert_allclose(rows.J @ ydot, omega_world, atol=1e-5)


def test_inequality_tasks_bound_towards_their_safe_side():
    model = robots.load("robust")
    eta = np.array([10.0, 36.0, -37.0, 0.2, 0.0, 0.0])
    ctx = _ctx(model, eta, model.q0)
    ctx.altitude = 0.5
    low, _ = T.MinimumAltitude("ma", model.nv, h_min=1.0).evaluate(ctx)
    assert low.lower[0] > 0  # below h_min: the altitude must increase
    tilt, err = T.HorizontalAttitude("ha", model.nv).evaluate(ctx)
    assert err == pytest.approx(0.2) and tilt.upper[0] < 0  # too tilted: the tilt must decrease


def test_unknown_task_type_and_parameter_are_rejected():
    with pytest.raises(Exception, match="unknown task type 'warp'"):
        T.make_task("warp", "x", 13)
    with pytest.raises(Exception, match="unknown parameter"):
        T.make_task("altitude", "x", 13, h_max=3)


def test_horizontal_attitude_is_free_when_exactly_level():
    """Level, the tilt has no direction and iCAT's activation Inc(0.025, 0.1) is 0: no bound
    (the QP acts only inside the activation band, docs/fidelity.md)."""
    model = robots.load("dexrov")
    ctx = _ctx(model, np.array([0.0, 0.0, -30.0, 0.0, 0.0, 0.7]), model.q0)
    rows, tilt = T.HorizontalAttitude("ha", model.nv).evaluate(ctx)
    assert tilt == 0.0 and rows.m == 1
    assert np.isinf(rows.upper).all() and np.isinf(rows.lower).all()
    np.testing.assert_allclose(rows.activation, 0.0)
