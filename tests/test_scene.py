"""Requirements of the scene (docs/scenes.md): constants, seafloor height, ray casting, altitude
sensor."""

from __future__ import annotations

import math

import hqp.robots as robots
import numpy as np
import pytest

from hqp.errors import ConfigurationError, NonFiniteError

FLOOR = robots.Seafloor()
SENSOR = robots.AltitudeSensor(FLOOR)


def brute_force_hit(origin, direction, max_range=100.0, step=1e-3):
    """Reference ray cast: dense sampling, then bisection to machine precision."""
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    ts = np.arange(0.0, max_range + step, step)
    pts = np.asarray(origin, float) + ts[:, None] * d
    f = pts[:, 2] - FLOOR.height(pts[:, 0], pts[:, 1])
    below = np.flatnonzero(f <= 0)
    if below.size == 0:
        return math.inf
    lo, hi = ts[below[0] - 1], ts[below[0]]
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        p = np.asarray(origin, float) + mid * d
        lo, hi = (mid, hi) if p[2] - FLOOR.height(p[0], p[1]) > 0 else (lo, mid)
    return 0.5 * (lo + hi)


def pose(eta):
    return robots.pose_from_eta(np.asarray(eta, float))


def test_scene_constants_match_spec():
    np.testing.assert_array_equal(robots.ROCK_CENTER, [12.2025, 37.3748, -39.886])
    np.testing.assert_array_equal(robots.PIPE_CENTER, [-1.94, 10.66, -31.47])
    assert robots.ROCK_RADIUS == 0.3 and robots.PIPE_RADIUS == 0.3


def test_floor_height_is_the_spec_formula_and_vectorised():
    def G(x, y, cx, cy, sx, sy):
        return math.exp(-((x - cx) ** 2) / (2 * sx**2) - (y - cy) ** 2 / (2 * sy**2))

    rng = np.random.default_rng(0)
    xs, ys = rng.uniform(40, 60, 20), rng.uniform(-20, 20, 20)
    expected = [
        -40.2
        + 4.6 * G(x, y, 48.5, 12.5, 3, 3)
        + 6.5 * G(x, y, 49.2, 0, 6, 2.5)
        + 3.9 * G(x, y, 50, -13.5, 4, 4)
        for x, y in zip(xs, ys, strict=True)
    ]
    np.testing.assert_allclose(FLOOR.height(xs, ys), expected, rtol=0, atol=1e-12)
    assert isinstance(FLOOR.height(48.5, 12.5), float)
    assert FLOOR.height(xs.reshape(4, 5), ys.reshape(4, 5)).shape == (4, 5)
    assert FLOOR.height(*robots.ROCK_CENTER[:2]) == pytest.approx(-40.2, abs=1e-12)  # flat there


def test_floor_reproduces_the_exercise_2_route_profile():
    cruise = -33.0
    assert cruise - FLOOR.height(48.5, 11.5) == pytest.approx(2.85, abs=5e-3)  # start
    assert cruise - FLOOR.height(50.0, -12.5) == pytest.approx(3.42, abs=5e-3)  # goal
    s = np.linspace(0, 1, 20001)
    x, y = 48.5 + 1.5 * s, 11.5 - 24.0 * s
    gap = cruise - FLOOR.height(x, y)
    # docs/scenes.md quotes 0.81 m for the ridge on the route actually flown; on the straight line
    # start → goal the formula gives 0.69 m (x ≈ 49.25 at y = 0). Either way: < 1 m, at y ≈ 0.
    assert 0.6 < gap.min() < 0.9
    assert abs(y[gap.argmin()]) < 0.5


def test_clearance_is_the_vertical_gap():
    pts = np.array([[12.2, 37.4, -38.0], [49.2, 0.0, -33.0]])
    np.testing.assert_allclose(
        FLOOR.clearance(pts), [2.2, -33.0 - FLOOR.height(49.2, 0.0)], atol=1e-12
    )
    assert FLOOR.clearance(pts[0]) == pytest.approx(2.2, abs=1e-12)
    with pytest.raises(ConfigurationError):
        FLOOR.clearance([1.0, 2.0])


def test_level_vehicle_over_flat_floor_measures_its_height():
    d, a = SENSOR.measure(pose([12.2, 37.4, -38.0, 0, 0, 0.7]))
    assert d == pytest.approx(2.2, abs=1e-9) and a == pytest.approx(2.2, abs=1e-9)
    assert FLOOR.raycast([12.2, 37.4, -38.0], [0, 0, -5.0]) == pytest.approx(2.2, abs=1e-9)


@pytest.mark.parametrize(("roll", "pitch"), [(0.3, 0.0), (0.0, -0.25), (0.2, 0.35)])
def test_tilted_vehicle_over_flat_floor_projection_equals_clearance(roll, pitch):
    wTv = pose([12.2, 37.4, -38.0, roll, pitch, 1.1])
    cos_tilt = wTv[2, 2]  # cos of the angle between z_v and z_w
    d, a = SENSOR.measure(wTv)
    assert d == pytest.approx(2.2 / cos_tilt, abs=1e-9)  # slant range is longer than the height
    assert a == pytest.approx(d * cos_tilt, abs=1e-12)
    assert a == pytest.approx(FLOOR.clearance(wTv[:3, 3]), abs=1e-9)  # flat: projection is exact


def test_level_vehicle_over_slope_measures_true_clearance():
    for x, y in [(49.2, 2.5), (47.0, 10.0), (52.0, -11.0)]:
        wTv = pose([x, y, -33.0, 0, 0, 0])
        d, a = SENSOR.measure(wTv)
        assert d == a == pytest.approx(FLOOR.clearance(wTv[:3, 3]), abs=1e-9)


def test_tilted_vehicle_over_slope_projection_is_wrong_but_hit_is_exact():
    wTv = pose([49.2, 2.5, -33.0, 0.0, 0.3, 1.5708])  # over the steep flank of the ridge
    d, a = SENSOR.measure(wTv)
    origin, direction = wTv[:3, 3], -wTv[:3, 2]
    hit = origin + d * direction
    assert hit[2] == pytest.approx(FLOOR.height(hit[0], hit[1]), abs=1e-9)  # on the floor
    assert d == pytest.approx(brute_force_hit(origin, direction), abs=1e-9)  # the first hit
    clearance = FLOOR.clearance(origin)
    assert a == pytest.approx(d * wTv[2, 2], abs=1e-12)
    assert abs(a - clearance) > 0.05  # docs/scenes.md: the projection misjudges a slope when tilted


@pytest.mark.parametrize(
    ("origin", "direction"),
    [
        ([30.0, 0.0, -36.5], [1.0, 0.0, 0.0]),  # horizontal ray into the ridge (grazing start)
        ([49.2, -20.0, -34.5], [0.0, 1.0, -0.05]),  # shallow ray over the three bumps
        ([40.0, 5.0, -30.0], [0.7, -0.3, -0.4]),
    ],
)
def test_raycast_finds_the_first_hit_of_oblique_rays(origin, direction):
    expected = brute_force_hit(origin, direction)
    assert math.isfinite(expected)
    assert FLOOR.raycast(origin, direction) == pytest.approx(expected, abs=1e-9)


def test_no_hit_is_infinite():
    assert FLOOR.raycast([12.2, 37.4, -38.0], [0, 0, 1.0]) == math.inf  # pointing up
    assert FLOOR.raycast([12.2, 37.4, 70.0], [0, 0, -1.0]) == math.inf  # floor 110 m away
    assert FLOOR.raycast([12.2, 37.4, 70.0], [0, 0, -1.0], max_range=120.0) == pytest.approx(110.2)
    assert SENSOR.measure(pose([12.2, 37.4, -38.0, math.pi, 0, 0])) == (math.inf, math.inf)
    short_sensor = robots.AltitudeSensor(FLOOR, max_range=1.0)  # floor 2.2 m below
    assert short_sensor.measure(pose([12.2, 37.4, -38.0, 0, 0, 0])) == (math.inf, math.inf)


def test_raycast_from_below_the_floor_is_zero_and_bad_rays_raise():
    assert FLOOR.raycast([12.2, 37.4, -41.0], [0, 0, -1.0]) == 0.0
    with pytest.raises(ConfigurationError):
        FLOOR.raycast([0, 0, 0], [0, 0, 0])
    with pytest.raises(NonFiniteError):
        FLOOR.raycast([0, np.nan, 0], [0, 0, -1])
    with pytest.raises(ConfigurationError):
        SENSOR.measure(np.diag([1.0, 1.0, 2.0, 1.0]))
