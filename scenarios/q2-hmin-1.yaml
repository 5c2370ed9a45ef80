name: q2-hmin-1
title: "Q2: safe waypoint navigation with a minimum altitude of 1 m (report Table 1)"
description: >
  Exercise 1.2 (Q2.3). The vehicle crosses 24 m of uneven seafloor at the cruise depth -33 m,
  from [48.5, 11.5] to [50, -12.5], with the minimum altitude task on top of horizontal attitude
  and vehicle position. With h_min = 1 m the task only activates over the ridge (0.81 m below the cruise depth at
  y ~ 0): the vehicle climbs over it and then reaches its goal, which is 3.42 m above the floor.
  The minimum altitude task is the report's (Q2.2): reference 0.2(h_min - a) + 1 (gain 0.2 and
  bias 1 m/s from the author's code, ComputeTaskReferences.m: `0.2*(ma-a)+1`), activation
  Dec(h_min, h_min + 0.5) over [h_min, h_min + 0.5] (report; ComputeActivationFunctions.m), no
  safety buffer. The QP bound is built from the same reference and band (docs/fidelity.md):
  free above h_min + 0.5, a_dot >= 0.2(h_min - a) + 1 at full activation.
  The altitude is the sensor's projected range (flat-floor assumption, Q2.4).
  Report Q2.4 (the projected altitude is wrong on a slope and/or tilted) cannot be shown here:
  the projection d cos(tilt) equals the vertical clearance whenever the vehicle is level, and
  it stays level (largest |a - clearance| over the crossing 7e-15 m, tilt 0; measured). What it
  misses is the distance to the slope itself: on the steepest flank (slope 1.48) the floor is
  h / sqrt(1 + 1.48^2) = 0.56 h away along its normal (docs/fidelity.md).
robot: robust
duration: 70.0
quick_duration: 4.0
start:
  eta: [48.5, 11.5, -33.0, 0.0, 0.0, -1.5707963267948966]
tasks:
  minimum_altitude:  # report Q2.2 / author's code: gain 0.2, bias 1, band [h_min, h_min + 0.5]
    type: minimum_altitude
    h_min: 1.0
    gain: 0.2
    bias: 1.0
    delta: 0.5
  horizontal_attitude: {type: horizontal_attitude}
  vehicle_position:
    type: vehicle_position
    goal: [50.0, -12.5, -33.0, 0.0, 0.0, -1.5707963267948966]
hierarchy: [minimum_altitude, horizontal_attitude, vehicle_position]
actions:
  - name: navigation
    tasks: [minimum_altitude, horizontal_attitude, vehicle_position]
criteria:
  - name: clearance never below h_min once reached
    metric: clearance_margin_once_reached
    task: minimum_altitude
    above: 0.0
    why: >
      the exercise's safety requirement, on the true vertical clearance z - z_floor(x, y) (not
      the sensor's projection): from the first time the clearance is at least h_min it must never
      drop below it again. Threshold 0 = the requirement itself.
  - name: goal reached
    metric: final_error
    task: vehicle_position
    below: 0.05
    why: >
      the goal lies 3.42 m above the floor, above h_min + 0.5 = 1.5 m, so nothing
      conflicts with it at the end: 24 m at 0.5 m/s (~50 s) then the 2 s time constant of the
      position task; within 70 s the error is well below 5 cm.
  - name: task not active at first
    metric: max_activation
    task: minimum_altitude
    before: 10.0
    below: 0.01
    why: >
      Report Q2.3: with 1 m "the vehicle immediately moves towards its goal, as the minimum
      altitude task is not activated in the first few seconds". The clearance starts at 2.85 m,
      above the band [1, 1.5] m, and the ridge is ~20 s away: over the first 10 s the task's
      activation must stay below 0.01 (it is 1 from the start with 5 or 10 m).
