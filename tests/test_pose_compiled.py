"""The compiled rows of the pose tasks (scenarios/pose_compiled.py, issue 9i: tool position and
vehicle position) against an independent numpy evaluation to round-off (1e-14) on random states,
a 1e-12 error caught, the uncompiled functions bit for bit, and the fallback at antiparallel
frames."""

from __future__ import annotations

import numpy as np
import pytest
from hqp.scenarios.pose_compiled import tool_rows, vehicle_rows
from hqp.scenarios.tasks import Context, ToolPosition, VehiclePosition

from hqp import robots
from hqp.rotations import VERSOR_LEMMA_SIN_EPS, saturate, versor_lemma

#: Agreement of the compiled rows with the numpy ones: the products differ only by the fused
#: multiply-adds of OpenBLAS (a few ulp of O(1) entries). Relative to each 3-block's magnitude,
#: or to the gain (the rate of a unit error) where the block is smaller.
ROUND_OFF = 1e-14
ROBOTS = [("robust", "maris"), ("dexrov", "maris"), ("dexrov", "xarm7")]


def _reference(kin, wTg, gain, limit):
    """``ẋ`` and ``‖lin‖`` from hqp.rotations (another σ formula, numpy's saturation) and
    matmul products, in <v> (the world-frame ``wTv⁻¹ wTg`` would add the round-off of 40 m
    coordinates, 7e-15 per ulp)."""
    wRv = robots.rot(*kin.eta[3:])
    rho = versor_lemma(wRv.T @ wTg[:3, :3], kin.vTt[:3, :3])
    lin = wRv.T @ (wTg[:3, 3] - kin.eta[:3]) - kin.vTt[:3, 3]
    return np.concatenate([saturate(-gain * rho, limit), saturate(gain * lin, limit)]), float(
        np.linalg.norm(lin)
    )


def _agree(fast, slow, gain) -> bool:
    for b in (slice(0, 3), slice(3, 6)):
        scale = max(float(np.abs(slow[b]).max()), gain)
        if np.abs(fast[b] - slow[b]).max() > ROUND_OFF * scale:
            return False
    return True


def _cases(count, seed=11):
    """Random states and goals: vehicles tilted anyhow, goals near (inside the saturation) and
    far from the tool, goal rotations anywhere."""
    rng = np.random.default_rng(seed)
    for i in range(count):
        name, arm = ROBOTS[i % len(ROBOTS)]
        model = robots.load(name, arm=arm)
        eta = np.array([*rng.uniform(-40.0, 40.0, 3), *rng.uniform(-np.pi, np.pi, 3)])
        q = rng.uniform(model.jlmin, model.jlmax)
        kin = model.trusted_kinematics(eta, q)
        wTt = robots.pose_from_eta(eta) @ kin.vTt
        offset = rng.normal(size=3) * (0.05 if i % 2 else 3.0)
        wTg = robots.homogeneous(robots.rot(*rng.uniform(-np.pi, np.pi, 3)), wTt[:3, 3] + offset)
        gain, limit = (0.2, 0.2) if i % 3 else (0.7, 5.0)
        yield kin, wTg, gain, limit


def _compiled(kin, wTg, gain, limit, f=tool_rows):
    out = np.empty(6)
    goal = np.vstack((wTg[:3, :3], wTg[:3, 3]))
    error, ok = f(kin.wRv, kin.vTt, kin.eta, goal, gain, limit, VERSOR_LEMMA_SIN_EPS, out)
    return out, error, ok


def test_compiled_tool_rows_are_the_numpy_rows_to_round_off():
    for kin, wTg, gain, limit in _cases(600):
        fast, error, ok = _compiled(kin, wTg, gain, limit)
        slow, slow_error = _reference(kin, wTg, gain, limit)
        assert ok
        assert _agree(fast, slow, gain), (fast - slow, slow)
        assert abs(error - slow_error) <= ROUND_OFF * max(slow_error, 1.0)


def test_a_1e12_error_is_caught_by_the_comparison():
    """The tolerance above is strict enough to see an error 100 times larger in one entry."""
    caught = 0
    for kin, wTg, gain, limit in _cases(100, seed=5):
        fast, _, _ = _compiled(kin, wTg, gain, limit)
        slow, _ = _reference(kin, wTg, gain, limit)
        i = int(np.argmax(np.abs(slow)))
        wrong = fast.copy()
        wrong[i] *= 1.0 + 1e-12
        caught += not _agree(wrong, slow, gain)
    assert caught == 100


def test_compiled_tool_rows_are_the_uncompiled_function_bit_for_bit():
    """numba compiles the same operations (no fast-math, no contraction into fused
    multiply-adds): its answer is the Python-float answer of ``py_func``."""
    for kin, wTg, gain, limit in _cases(200, seed=3):
        fast, error, ok = _compiled(kin, wTg, gain, limit)
        slow, slow_error, slow_ok = _compiled(kin, wTg, gain, limit, tool_rows.py_func)
        assert (ok, error) == (slow_ok, slow_error)
        assert fast.tobytes() == slow.tobytes()


@pytest.mark.parametrize("angle", [np.pi, 0.0])
def test_antiparallel_frames_decline_and_the_task_takes_the_reference(angle):
    """At 180° the compiled rows decline (the versor lemma's axis is then the reference's special
    case); the task answers with :meth:`ToolPosition.reference_rows`. Parallel frames give 0."""
    model = robots.load("dexrov")
    eta = np.array([1.0, 2.0, -30.0, 0.1, -0.2, 0.3])
    kin = model.trusted_kinematics(eta, model.q0.copy())
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    turn = robots.rot(0.0, 0.0, 0.0) if angle == 0.0 else 2.0 * np.outer(axis, axis) - np.eye(3)
    # M = vRt vRgᵀ = turn  ⇔  vRg = turnᵀ vRt, wRg = wRv vRg
    wRg = kin.wRv @ turn.T @ kin.vTt[:3, :3]
    position = robots.pose_from_eta(eta)[:3, :3] @ kin.vTt[:3, 3] + eta[:3] + [0.1, 0.0, 0.0]
    wTg = robots.homogeneous(wRg, position)
    _, _, ok = _compiled(kin, wTg, 0.2, 0.2)
    assert ok is (angle == 0.0)
    task = ToolPosition("tool", model.nv, goal_position=position.tolist())
    task._goal[:3] = task._wRg = wRg  # the goal rotation as built (not through rpy)
    rows, error = task.evaluate(Context(t=0.0, kin=kin, model=model))
    slow, slow_error = _reference(kin, wTg, 0.2, 0.2)
    assert _agree(rows.target, slow, 0.2) and abs(error - slow_error) < 1e-14
    if angle:
        assert np.abs(slow[:3]).max() == pytest.approx(0.2)  # π rad, saturated


# ---- vehicle position ---------------------------------------------------------------------------

COMPONENTS = ("both", "linear", "angular")


def _vehicle_reference(eta, wTg, gain, limits, components):
    """``(J, ẋ, ‖lin‖)`` from hqp.rotations and matmul: ``lin = ʷp_g − ʷp_v``, ``ρ(wRg, wRv)``."""
    wRv = robots.rot(*eta[3:])
    lin = wTg[:3, 3] - eta[:3]
    rho = versor_lemma(wTg[:3, :3], wRv)
    blocks, rows = [], []
    Z = np.zeros((3, 3))
    if components != "angular":
        blocks.append(saturate(gain * lin, limits[0]))
        rows.append(np.hstack([wRv, Z]))
    if components != "linear":
        blocks.append(saturate(-gain * rho, limits[1]))
        rows.append(np.hstack([Z, wRv]))
    return np.vstack(rows), np.concatenate(blocks), float(np.linalg.norm(lin))


def _vehicle_cases(count, seed=21):
    rng = np.random.default_rng(seed)
    for i in range(count):
        eta = np.array([*rng.uniform(-40.0, 40.0, 3), *rng.uniform(-np.pi, np.pi, 3)])
        goal = eta[:3] + rng.normal(size=3) * (0.3 if i % 2 else 5.0)
        wTg = robots.homogeneous(robots.rot(*rng.uniform(-np.pi, np.pi, 3)), goal)
        gain, limits = (0.5, (0.5, 0.3)) if i % 3 else (0.9, (50.0, 20.0))
        yield eta, wTg, gain, limits, COMPONENTS[i % 3]


def _vehicle_compiled(eta, wTg, gain, limits, components, f=vehicle_rows, n_arm=7):
    m = 6 if components == "both" else 3
    J, out = np.zeros((m, n_arm + 6)), np.empty(m)
    wanted = np.array(
        [
            limits[0] if components != "angular" else -1.0,
            limits[1] if components != "linear" else -1.0,
        ]
    )
    goal = np.vstack((wTg[:3, :3], wTg[:3, 3]))
    error, ok = f(robots.rot(*eta[3:]), eta, goal, gain, wanted, VERSOR_LEMMA_SIN_EPS, J, out)
    return J[:, n_arm:], out, error, ok


def test_compiled_vehicle_rows_are_the_numpy_rows_to_round_off():
    for eta, wTg, gain, limits, components in _vehicle_cases(600):
        J, fast, error, ok = _vehicle_compiled(eta, wTg, gain, limits, components)
        J_ref, slow, slow_error = _vehicle_reference(eta, wTg, gain, limits, components)
        assert ok
        assert J.tobytes() == J_ref.tobytes()  # copies of wRv: exact
        assert _agree(fast, slow, gain) if fast.size == 6 else _agree3(fast, slow, gain)
        assert abs(error - slow_error) <= ROUND_OFF * max(slow_error, 1.0)


def _agree3(fast, slow, gain) -> bool:
    return np.abs(fast - slow).max() <= ROUND_OFF * max(float(np.abs(slow).max()), gain)


def test_vehicle_rows_comparison_catches_a_1e12_error():
    caught = 0
    for eta, wTg, gain, limits, components in _vehicle_cases(90, seed=8):
        _, fast, _, _ = _vehicle_compiled(eta, wTg, gain, limits, components)
        _, slow, _ = _vehicle_reference(eta, wTg, gain, limits, components)
        fast[int(np.argmax(np.abs(slow)))] *= 1.0 + 1e-12
        caught += not (_agree(fast, slow, gain) if fast.size == 6 else _agree3(fast, slow, gain))
    assert caught == 90


def test_compiled_vehicle_rows_are_the_uncompiled_function_bit_for_bit():
    for case in _vehicle_cases(150, seed=9):
        J, fast, error, ok = _vehicle_compiled(*case)
        J2, slow, slow_error, slow_ok = _vehicle_compiled(*case, f=vehicle_rows.py_func)
        assert (ok, error) == (slow_ok, slow_error)
        assert fast.tobytes() == slow.tobytes() and J.tobytes() == J2.tobytes()


@pytest.mark.parametrize("components", COMPONENTS)
def test_vehicle_task_is_its_reference_rows_and_falls_back_when_antiparallel(components):
    """The task's rows are its numpy reference's to round-off; turned by π from the goal, the
    compiled rows decline (if the angular block is asked for) and the reference answers."""
    model = robots.load("robust")
    eta = np.array([10.0, 36.0, -37.0, 0.1, -0.2, 0.3])
    kin = model.trusted_kinematics(eta, model.q0.copy())
    for rpy in ([0.05, -0.06, 0.5], [0.1 + np.pi, -0.2, 0.3]):  # generic; π about x from η
        task = VehiclePosition("v", model.nv, goal=[11.0, 36.5, -37.2, *rpy], components=components)
        rows, error = task.evaluate(Context(t=0.0, kin=kin, model=model))
        J, xdot, slow_error = task.reference_rows(kin)
        _, _, _, ok = _vehicle_compiled(eta, task.wTg, 0.5, (0.5, 0.3), components)
        assert ok is (rpy[0] < 1.0 or components == "linear")
        assert rows.J.tobytes() == J.tobytes()
        assert np.abs(rows.target - xdot).max() <= ROUND_OFF and error == slow_error
