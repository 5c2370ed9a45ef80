"""What a Monte-Carlo sweep varies, how each sample is drawn, and the simulation it runs.

The variations come from the scenario file's ``sweep:`` section, overridden key by key on the
command line (``--vary start.position=0.5``); without either, :data:`DEFAULT_VARIATIONS`.

=======================  =========================================================  =========
key                      draw (per sample)                                          unit
=======================  =========================================================  =========
``start.position``       offset of x, y, z ~ U(−h, h); a number or ``[hx, hy, hz]``  m
``start.yaw``            offset of the start yaw ~ U(−h, h)                         rad
``start.q``              offset of each joint ~ U(−h, h), clipped into its limits   rad
``gains``                every task gain × (1 + U(−r, r)), one draw per task         relative
``disturbance``          ``amplitude`` ~ U(lo, hi) (a number a: [0, a]) of the       m/s, Hz
                         world-frame current ``A·sin(2π f t)·d``; ``direction``:
                         ``horizontal`` (uniform angle), ``any`` (uniform on the
                         sphere) or a fixed vector; ``frequency`` f (default 0.2)
``altitude_noise``       σ of the Gaussian noise added to every altitude reading    m
``seafloor_offset``      the floor's height offset ~ U(−h, h)                       m
=======================  =========================================================  =========

The disturbance is the one the coordination scheme (Q10) compensates: in a scenario with a
``coordination:`` section it replaces that section's amplitude and direction; elsewhere it
acts on the vehicle without the controller knowing of it.

**Random numbers** (numpy ``Generator``/``PCG64``): quantity ``k`` of sample ``i`` under seed
``s`` is drawn from its own stream ``SeedSequence(s, spawn_key=(i, k))`` (``k`` fixed in
:data:`STREAMS`). A sample is thus the same whichever worker draws it, in whatever order, for
every solver (paired comparisons), whatever other quantities vary, and however many samples
the campaign has (growing ``N`` keeps the first samples).
"""

from __future__ import annotations

import copy
import math
from dataclasses import asdict, dataclass, field

import numpy as np
import yaml
from hqp.scenarios.simulator import Simulation
from hqp.scenarios.spec import Coordination, ScenarioError
from hqp.scenarios.tasks import TASK_TYPES

#: Used when neither the scenario file nor the command line says what varies.
DEFAULT_VARIATIONS = {
    "start": {"position": 0.5, "yaw": 0.1},
    "gains": 0.2,
    "altitude_noise": 0.02,
    "seafloor_offset": 0.2,
}
#: The random stream index of each quantity (never renumber: stored campaigns depend on it).
STREAMS = {
    "position": 0,
    "yaw": 1,
    "q": 2,
    "gains": 3,
    "amplitude": 4,
    "direction": 5,
    "seafloor": 6,
    "altitude_noise": 7,
}
#: Keys a ``sweep:`` section may hold besides the variations.
CAMPAIGN_KEYS = ("seed", "samples")
DEFAULT_FREQUENCY_HZ = 0.2


@dataclass
class Variations:
    """The validated ``sweep:`` section (half-widths h, relative r, σ as in the table)."""

    position: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    yaw: float = 0.0
    q: float = 0.0
    gains: float = 0.0
    amplitude: list[float] = field(default_factory=lambda: [0.0, 0.0])
    direction: str | list[float] = "horizontal"
    frequency: float = DEFAULT_FREQUENCY_HZ
    altitude_noise: float = 0.0
    seafloor_offset: float = 0.0

    def as_dict(self) -> dict:
        return asdict(self)


def merge(section: dict | None, overrides: list[str]) -> tuple[dict, list[str]]:
    """The ``sweep:`` section with ``KEY=VALUE`` overrides (dotted keys, YAML values)."""
    data = copy.deepcopy(section) if section else {}
    for text in overrides:
        key, sep, value = str(text).partition("=")
        if not sep or not key.strip():
            raise ScenarioError(f"--vary {text!r}: expected KEY=VALUE, e.g. start.position=0.5")
        parts = key.strip().split(".")
        node = data
        for p in parts[:-1]:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise ScenarioError(f"--vary {text!r}: {p} is not a section")
        try:
            node[parts[-1]] = yaml.safe_load(value)
        except yaml.YAMLError as exc:
            raise ScenarioError(f"--vary {text!r}: unreadable value ({exc})") from None
    return data, list(overrides)


def parse(section: dict, where: str) -> Variations:
    """Validate a merged ``sweep:`` section; errors name ``where`` (the file) and the key."""

    def err(key: str, problem: str) -> ScenarioError:
        return ScenarioError(f"{where}: sweep.{key}: {problem}")

    if not isinstance(section, dict):
        raise err("(section)", "must be a mapping")
    data = {k: v for k, v in section.items() if k not in CAMPAIGN_KEYS}
    if not data:
        data = copy.deepcopy(DEFAULT_VARIATIONS)
    allowed = {"start", "gains", "disturbance", "altitude_noise", "seafloor_offset"}
    for key in data:
        if key not in allowed:
            raise err(
                key, f"unknown key (allowed: {', '.join(sorted(allowed | {*CAMPAIGN_KEYS}))})"
            )
    v = Variations()
    start = _mapping(err, "start", data.get("start", {}), {"position", "yaw", "q"})
    if "position" in start:
        p = start["position"]
        p = [p, p, p] if not isinstance(p, list) else p
        if len(p) != 3:
            raise err("start.position", f"must be a number or 3 numbers, got {start['position']!r}")
        v.position = [_width(err, "start.position", x) for x in p]
    v.yaw = _width(err, "start.yaw", start.get("yaw", 0.0))
    v.q = _width(err, "start.q", start.get("q", 0.0))
    v.gains = _width(err, "gains", data.get("gains", 0.0))
    if v.gains >= 1.0:
        raise err("gains", f"relative spread must be < 1 (a gain stays positive), got {v.gains}")
    dist = _mapping(
        err, "disturbance", data.get("disturbance", {}), {"amplitude", "direction", "frequency"}
    )
    amp = dist.get("amplitude", 0.0)
    amp = [0.0, amp] if not isinstance(amp, list) else amp
    if len(amp) != 2:
        raise err("disturbance.amplitude", f"must be a number or [low, high], got {amp!r}")
    v.amplitude = [_width(err, "disturbance.amplitude", a) for a in amp]
    if v.amplitude[0] > v.amplitude[1]:
        raise err("disturbance.amplitude", f"low > high in {amp!r}")
    v.direction = _direction(err, dist.get("direction", "horizontal"))
    v.frequency = _width(err, "disturbance.frequency", dist.get("frequency", DEFAULT_FREQUENCY_HZ))
    v.altitude_noise = _width(err, "altitude_noise", data.get("altitude_noise", 0.0))
    v.seafloor_offset = _width(err, "seafloor_offset", data.get("seafloor_offset", 0.0))
    return v


def _mapping(err, key, value, allowed) -> dict:
    if not isinstance(value, dict):
        raise err(key, f"must be a mapping of {', '.join(sorted(allowed))}")
    for k in value:
        if k not in allowed:
            raise err(f"{key}.{k}", f"unknown key (allowed: {', '.join(sorted(allowed))})")
    return value


def _width(err, key, value) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise err(key, f"must be a finite number ≥ 0, got {value!r}")
    if value < 0:
        raise err(key, f"must be ≥ 0, got {value!r}")
    return float(value)


def _direction(err, value) -> str | list[float]:
    if value in ("horizontal", "any"):
        return value
    d = np.asarray(value, dtype=float) if isinstance(value, list) else None
    if d is None or d.shape != (3,) or not np.all(np.isfinite(d)) or not np.linalg.norm(d) > 0:
        raise err(
            "disturbance.direction", f"horizontal, any or a non-zero [x, y, z]; got {value!r}"
        )
    return (d / np.linalg.norm(d)).tolist()


def stream(seed: int, index: int, quantity: str) -> np.random.Generator:
    """The generator of ``quantity`` for sample ``index`` (see the module docstring)."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index, STREAMS[quantity])))


@dataclass
class Sample:
    """One drawn sample (everything but the per-step altitude noise, drawn while running)."""

    index: int
    d_position: np.ndarray
    d_yaw: float
    gain_factors: dict[str, float]
    amplitude: float
    direction: np.ndarray
    floor_offset: float


def draw(v: Variations, seed: int, index: int, scenario) -> Sample:
    def uniform(quantity, half, size=None):
        return stream(seed, index, quantity).uniform(-1.0, 1.0, size) * half

    gained = sorted(
        n for n, (kind, _) in scenario.tasks.items() if "gain" in TASK_TYPES[kind].defaults
    )
    factors = 1.0 + uniform("gains", v.gains, len(gained))
    lo, hi = v.amplitude
    if isinstance(v.direction, list):
        direction = np.asarray(v.direction)
    elif v.direction == "horizontal":
        angle = stream(seed, index, "direction").uniform(0.0, 2 * np.pi)
        direction = np.array([np.cos(angle), np.sin(angle), 0.0])
    else:  # uniform on the sphere: a normalised standard Gaussian vector
        g = stream(seed, index, "direction").standard_normal(3)
        direction = g / np.linalg.norm(g)
    return Sample(
        index=index,
        d_position=uniform("position", np.asarray(v.position), 3),
        d_yaw=float(uniform("yaw", v.yaw)),
        gain_factors=dict(zip(gained, map(float, factors), strict=True)),
        amplitude=float(stream(seed, index, "amplitude").uniform(lo, hi)),
        direction=direction,
        floor_offset=float(uniform("seafloor", v.seafloor_offset)),
    )


def perturbed(scenario, sample: Sample, v: Variations):
    """A copy of ``scenario`` with the sample's start pose, gains and disturbance."""
    sc = copy.deepcopy(scenario)
    sc.eta0 = sc.eta0.copy()
    sc.eta0[:3] += sample.d_position
    sc.eta0[5] += sample.d_yaw
    for name, factor in sample.gain_factors.items():
        kind, params = sc.tasks[name]
        gain = params.get("gain", TASK_TYPES[kind].defaults["gain"])
        sc.tasks[name] = (kind, {**params, "gain": float(gain) * factor})
    if sc.coordination is not None and v.amplitude[1] > 0:
        sc.coordination = Coordination(sample.amplitude, v.frequency, sample.direction.copy())
    return sc


class SweepSimulation(Simulation):
    """:class:`Simulation` of one sample: shifted floor, noisy altitude, the current, start q."""

    def __init__(self, scenario, solver, v: Variations, seed: int, index: int):
        self.sample = draw(v, seed, index, scenario)
        super().__init__(perturbed(scenario, self.sample, v), solver)
        from hqp.robots import AltitudeSensor, Seafloor

        floor = Seafloor()
        self.seafloor = Seafloor(floor.base_height + self.sample.floor_offset, floor.bumps)
        sensor = self.sensor  # set by Simulation.__init__
        if sensor is not None:
            self.sensor = AltitudeSensor(self.seafloor, sensor.max_range)
        model, sc = self.model, self.scenario
        q0 = (model.q0 if sc.q0 is None else sc.q0).copy()
        dq = stream(seed, index, "q").uniform(-1.0, 1.0, q0.size) * v.q
        sc.q0 = np.clip(q0 + dq, model.jlmin, model.jlmax)
        self.d_q = sc.q0 - q0
        self.noise_sigma = v.altitude_noise
        self._noise = stream(seed, index, "altitude_noise")
        self._current = None
        if sc.coordination is None and self.sample.amplitude > 0:
            self._current = Coordination(self.sample.amplitude, v.frequency, self.sample.direction)

    def _altitude(self, eta):
        a = super()._altitude(eta)
        if self.noise_sigma > 0 and math.isfinite(a):
            a += float(self._noise.normal(0.0, self.noise_sigma))
        return a

    def _disturbance(self, t, kin):
        if self._current is None:
            return super()._disturbance(t, kin)
        return np.concatenate([kin.wRv.T @ self._current.velocity(t), np.zeros(3)])

    def sample_columns(self) -> dict:
        """The sample's drawn values, as ``p_*`` columns of the results table."""
        s = self.sample
        cols = {
            "p_dx": s.d_position[0],
            "p_dy": s.d_position[1],
            "p_dz": s.d_position[2],
            "p_dyaw": s.d_yaw,
            "p_dq_max": float(np.max(np.abs(self.d_q), initial=0.0)),
        }
        cols.update({f"p_gain_{n}": f for n, f in s.gain_factors.items()})
        cols.update(
            p_disturbance=s.amplitude,
            p_dir_x=s.direction[0],
            p_dir_y=s.direction[1],
            p_dir_z=s.direction[2],
            p_floor_offset=s.floor_offset,
            p_altitude_noise=self.noise_sigma,
        )
        return {k: float(v) for k, v in cols.items()}
