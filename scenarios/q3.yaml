name: q3
title: "Q3: basic landing, horizontal attitude above altitude (report Table 2)"
description: >
  Exercise 2.1. From [10.5, 37.5, -38] (2.2 m above the flat floor at -40.2, pitched by
  -0.06 rad) the vehicle lands with one action: the horizontal attitude safety task on top, the
  altitude task (altitude regulated to zero, equality) below it. The action ends when the
  sensed altitude is below 0.1 m; the mission then stops.
  No "level" criterion: the start tilt 0.06 rad is inside the horizontal-attitude band
  and nothing in this landing tilts the vehicle (the altitude task has no angular rows):
  with the horizontal-attitude task removed the tilt stays 0.06 rad all the same
  (measured, cascade), so such a criterion could not fail. No "landed" criterion either:
  the landing trigger is the altitude below 0.1 m, so a completed landing is a landing
  (docs/fidelity.md).
robot: robust
duration: 30.0
quick_duration: 3.0
start:
  eta: [10.5, 37.5, -38.0, 0.0, -0.06, 0.5]
tasks:
  horizontal_attitude: {type: horizontal_attitude}
  altitude: {type: altitude}
hierarchy: [horizontal_attitude, altitude]
actions:
  - name: landing
    tasks: [horizontal_attitude, altitude]
    until: {task: altitude, below: 0.1}
criteria:
  - name: landing completed
    metric: actions_completed
    above: 0.5
    why: >
      the landing trigger (altitude < 0.1 m) must fire within the 30 s horizon; from 2.2 m at
      gain 0.5 (0.5 m/s saturation) it takes ~6 s.
sweep:  # `hqp sweep q3` (docs/scale.md): what varies from landing to landing
  seed: 1
  samples: 1000
  start: {position: [1.0, 1.0, 0.5], yaw: 0.3, q: 0.1}
  gains: 0.3
  disturbance: {amplitude: [0.0, 0.1], direction: horizontal, frequency: 0.2}
  seafloor_offset: 0.5
  # No altitude noise by default: a noisy reading fires the landing trigger (altitude < 0.1 m)
  # early, above the floor (try `--vary altitude_noise=0.01`).
  altitude_noise: 0.0
