name: q3
title: "Q3: basic landing, horizontal attitude above altitude (report Table 2)"
description: >
  Exercise 2.1. From [10.5, 37.5, -38] (2.2 m above the flat floor at -40.2, pitched by
  -0.06 rad) the vehicle lands with one action: the horizontal attitude safety task on top, the
  altitude task (altitude regulated to zero, equality) below it. The action ends when the
  sensed altitude is below 0.1 m; the mission then stops.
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
  - name: landed
    metric: final_clearance
    below: 0.1
    why: >
      the true vertical clearance z - z_floor at the end (the floor is flat here, so it equals
      the sensed altitude); the exercise's landing threshold.
  - name: level throughout
    metric: max_tilt
    below: 0.1
    why: >
      the horizontal attitude task keeps the tilt below 0.1 rad (its full-activation threshold
      and QP bound); the start tilt 0.06 rad is inside that tolerance, so the vehicle must never
      tilt more while descending.
sweep:  # `hqp sweep q3` (docs/scale.md): what varies from landing to landing
  seed: 1
  samples: 1000
  start: {position: [1.0, 1.0, 0.5], yaw: 0.3, q: 0.1}
  gains: 0.3
  disturbance: {amplitude: [0.0, 0.1], direction: horizontal, frequency: 0.2}
  seafloor_offset: 0.5
  # No altitude noise here: the `landed` criterion (clearance < 0.1 m) equals the trigger's
  # threshold, so a noisy reading fires the trigger above 0.1 m and `landed` fails in every
  # sample (try `--vary altitude_noise=0.01`).
  altitude_noise: 0.0
