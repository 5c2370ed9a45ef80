"""Fast task assembly (issue 9e, docs/performance.md): the float-assembled tasks, the compiled
manipulability, the lean kinematics and the controller's cached plans give what their readable
references give, on random states."""

from __future__ import annotations

import numpy as np
import pytest
from hqp.scenarios import spec
from hqp.scenarios.controller import StepResult, _phase_plan
from hqp.scenarios.simulator import Simulation
from hqp.scenarios.tasks import TASK_TYPES, Context
from reference_tasks import REFERENCES

import hqp
from hqp import robots

#: Agreement of two evaluations of one formula in different operation orders (relative).
ROUND_OFF = 1e-12
ROBOTS = [("robust", "maris"), ("dexrov", "maris"), ("robust", "panda"), ("dexrov", "xarm7")]
ROCK = [12.2025, 37.3748, -39.886]
#: Parameters giving each task of REFERENCES its non-default branches.
PARAMS = {
    "vehicle_position": [
        {"goal": [10.5, 37.5, -38.0, 0.1, -0.06, 0.5]},
        {"goal": [10.5, 37.5, -38.0, 0.0, 0.0, 2.0], "components": "linear"},
        {"goal": [30.0, 37.5, -38.0, 0.0, 0.0, 2.0], "components": "angular"},
    ],
    "alignment_to_target": [{"target": ROCK}, {"target": ROCK, "bias": 0.1}],
    "distance_to_target": [{"target": ROCK}, {"target": [10.0, 36.0, -39.0], "r_max": 3.0}],
    "tool_position": [
        {"goal_position": ROCK, "goal_rpy": [0.0, np.pi, np.pi / 2]},
        {"goal_position": [10.2, 36.1, -37.5], "goal_rpy": [0.3, 0.2, -1.0], "saturation": 5.0},
    ],
    "joint_limits": [{}, {"delta": 0.6, "gain": 0.3}],
    "preferred_arm_shape": [{}, {"q_pref": [0.1, 1.2, 0.0, -1.2, 0.0, 0.3, 0.0]}],
}


def _close(a, b, what):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape, what
    assert np.array_equal(np.isinf(a), np.isinf(b)), what
    fin = np.isfinite(b)
    np.testing.assert_allclose(
        a[fin], b[fin], rtol=ROUND_OFF, atol=ROUND_OFF * (1 + np.abs(b[fin]).max(initial=0.0))
    )


def _states(model, rng, count):
    """Random states: vehicles tilted or level, near and far from the rock, joints anywhere in
    (and a little beyond) their limits."""
    for i in range(count):
        tilt = 0.0 if i % 5 == 0 else 0.4
        eta = np.array(
            [*rng.uniform([9.0, 35.0, -39.0], [14.0, 39.0, -36.0]), *rng.uniform(-tilt, tilt, 2)]
            + [rng.uniform(-np.pi, np.pi)]
        )
        q = rng.uniform(model.jlmin - 0.1, model.jlmax + 0.1)
        yield eta, q


@pytest.mark.parametrize("kind", sorted(REFERENCES))
@pytest.mark.parametrize(("name", "arm"), ROBOTS)
def test_float_assembled_tasks_give_the_readable_rows(kind, name, arm):
    model = robots.load(name, arm=arm)
    rng = np.random.default_rng(11)
    # (preferred_arm_shape without q_pref needs the model's: MARIS only)
    params = [
        p for p in PARAMS[kind] if kind != "preferred_arm_shape" or p or model.q_pref is not None
    ]
    for eta, q in _states(model, rng, 15):
        ctx = Context(t=0.0, kin=model.kinematics(eta, q), model=model, altitude=2.0)
        for p in params:
            fast, ref = TASK_TYPES[kind](kind, model.nv, **p), REFERENCES[kind](kind, model.nv, **p)
            for phase in (1.0, rng.uniform(), 0.0):
                (a, va), (b, vb) = fast.evaluate(ctx, phase), ref.evaluate(ctx, phase)
                assert type(a) is type(b) and a.name == b.name and a.icat == b.icat
                for field in ("J", "lower", "upper", "reference", "activation"):
                    _close(getattr(a, field), getattr(b, field), f"{kind} {p} {field}")
                _close(va, vb, f"{kind} {p} value")


@pytest.mark.parametrize(("name", "arm"), ROBOTS)
def test_compiled_manipulability_is_the_readable_one(name, arm):
    model = robots.load(name, arm=arm)
    rng = np.random.default_rng(4)
    compiled = 0
    for _ in range(40):
        kin = model.kinematics(rng.normal(size=6), rng.uniform(model.jlmin, model.jlmax))
        compiled += kin._compiled_manipulability is not None
        ref_mu = kin._manipulability_reference()
        ref_jac = kin.manipulability_jacobian_reference()
        _close(kin.manipulability, ref_mu, "mu")
        _close(kin.manipulability_jacobian, ref_jac, "Jmu")
    assert compiled >= 30  # the comparison is mostly about the compiled path


def test_compiled_manipulability_declines_at_a_singularity():
    """The stretched arm (σ_min ≈ 0): the kernel declines and the SVD path answers."""
    model = robots.load("robust")
    kin = model.kinematics(np.zeros(6), np.zeros(model.n_arm))
    assert kin._compiled_manipulability is None
    np.testing.assert_array_equal(
        kin.manipulability_jacobian, kin.manipulability_jacobian_reference()
    )
    assert kin.manipulability == kin._manipulability_reference()


def test_lean_kinematics_gives_pinocchio_full_frame_update():
    """One frame's placement (updateFramePlacement) instead of all of them: the same tool pose
    as ``framesForwardKinematics``."""
    import pinocchio as pin

    model = robots.load("dexrov")
    data = model.pin_model.createData()
    rng = np.random.default_rng(2)
    tool = model.pin_model.getFrameId("tool")
    for _ in range(10):
        q = rng.uniform(model.jlmin, model.jlmax)
        kin = model.trusted_kinematics(np.zeros(6), q)
        pin.framesForwardKinematics(
            model.pin_model, data, model.pinocchio_vehicle_frame_configuration(q)
        )
        np.testing.assert_array_equal(kin.vTt, data.oMf[tool].homogeneous)


@pytest.mark.parametrize("eTt", [None, robots.homogeneous(robots.rot(0.1, 0.2, 0.3), [0, 0, 0.2])])
def test_flange_jacobian_is_pinocchios_with_or_without_a_tool_offset(eTt):
    """With ``eTt = I`` the tool Jacobian serves as the flange's: the same numbers as asking
    Pinocchio for the flange frame's Jacobian; with an offset both are computed."""
    import pinocchio as pin

    model = robots.load("robust", eTt=eTt)
    assert model._tool_is_flange == (eTt is None)
    data = model.pin_model.createData()
    flange = model.pin_model.getFrameId(model.flange_frame)
    rng = np.random.default_rng(6)
    for _ in range(5):
        q = rng.uniform(model.jlmin, model.jlmax)
        kin = model.trusted_kinematics(np.zeros(6), q)
        q_pin = model.pinocchio_vehicle_frame_configuration(q)
        pin.computeJointJacobians(model.pin_model, data, q_pin)
        J = pin.getFrameJacobian(model.pin_model, data, flange, pin.LOCAL_WORLD_ALIGNED)
        np.testing.assert_array_equal(kin._J_flange, J)


def test_lazy_kinematics_computes_once_and_caches():
    model = robots.load("robust")
    kin = model.kinematics(np.array([1.0, 2.0, 3.0, 0.1, 0.2, 0.3]), model.q0)
    first = kin.wRv
    assert kin.wRv is first and "wRv" in vars(kin)
    np.testing.assert_array_equal(first, robots.rot(0.1, 0.2, 0.3))


@pytest.mark.parametrize("mission", ["q6", "q8"])
def test_cached_phase_plan_is_the_missions_phased_levels(mission):
    """The controller's per-transition plan reproduces :meth:`Mission.phased_levels` (names,
    levels and sequencing activations) before, during and after every transition."""
    sim = Simulation(spec.load(mission), hqp.ICAT())
    m = sim.mission
    for index in range(1, len(m.actions)):
        m.previous, m.index, m.t_switch = index - 1, index, 10.0
        for t in (10.0, 10.3, 10.99, 11.5):
            previous = m.previous if m.in_transition(t) else None
            plan = _phase_plan(m, previous, sim.tasks)
            s = m.blend(t) if previous is not None else 1.0
            got = {n: (1.0, s, 1.0 - s)[kind] for n, _, kind in plan.evaluators}
            want = [[n for n, _ in level] for level in m.phased_levels(t)]
            assert plan.levels == want
            assert got == dict(x for level in m.phased_levels(t) for x in level)
            assert plan.current == m.levels(m.action)


def test_step_result_built_is_the_dataclass():
    fields = dict(
        command=np.ones(3),
        evaluated={},
        levels=[],
        solved_levels=[],
        solutions=[],
        solve_time=1.0,
        task_time=2.0,
        old_levels=None,
        blend=0.5,
    )
    assert vars(StepResult.built(**fields)).keys() == vars(StepResult(**fields)).keys()
    assert repr(StepResult.built(**fields)) == repr(StepResult(**fields))
