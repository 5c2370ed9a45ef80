name: q2-hmin-10
title: "Q2: safe waypoint navigation with a minimum altitude of 10 m (report Table 1)"
description: >
  Exercise 1.2 (Q2.3). The vehicle crosses 24 m of uneven seafloor at the cruise depth -33 m,
  from [48.5, 11.5] to [50, -12.5], with the minimum altitude task on top of horizontal attitude
  and vehicle position. With h_min = 10 m the task is active from the start (2.85 m of clearance): the vehicle climbs
  at the capped rate while it travels, keeps at least h_min over the whole route and cannot
  descend to the goal, which is only 3.42 m above the floor.
  The minimum altitude task is the report's (Q2.2): reference 0.2(h_min - a) + 1 (gain 0.2 and
  bias 1 m/s from the author's code, ComputeTaskReferences.m: `0.2*(ma-a)+1`), activation
  Dec(h_min, h_min + 0.5) over [h_min, h_min + 0.5] (report; ComputeActivationFunctions.m), no
  safety buffer. The QP bound is built from the same reference and band (docs/fidelity.md):
  free above h_min + 0.5, a_dot >= 0.2(h_min - a) + 1 at full activation.
  The altitude is the sensor's projected range (flat-floor assumption, Q2.4).
robot: robust
duration: 90.0
quick_duration: 4.0
start:
  eta: [48.5, 11.5, -33.0, 0.0, 0.0, -1.5707963267948966]
tasks:
  minimum_altitude:  # report Q2.2 / author's code: gain 0.2, bias 1, band [h_min, h_min + 0.5]
    type: minimum_altitude
    h_min: 10.0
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
  - name: goal NOT reached
    metric: final_error
    task: vehicle_position
    above: 6.5
    why: >
      the goal is 3.42 m above the floor, the vehicle is kept at least h_min = 10 m above it, so
      the final position error cannot drop below 10 - 3.42 m: above 6.5 m the minimum altitude
      task has superseded the vertical part of the position task (reaching the goal gives ~0).
  - name: travels to above the goal
    metric: final_horizontal_error
    task: vehicle_position
    below: 1.0
    why: >
      the other tasks run in parallel: the horizontal part of the position task is not in
      conflict, so the vehicle still crosses the 24 m and ends above the goal. It is slow at the
      end because the saturation scales the whole linear reference by the large vertical error;
      1 m is far from the 24 m start distance.
  - name: task active at once
    metric: min_activation
    task: minimum_altitude
    before: 0.5
    above: 0.99
    why: >
      Report Q2.3: with 5 or 10 m "the minimum altitude task is immediately activated". The
      clearance starts at 2.85 m, below h_min, where Dec(h_min, h_min + 0.5) is 1: over the
      first 0.5 s the activation must stay above 0.99 (it is 0 with h_min = 1 m).
  - name: vehicle climbs at once
    metric: vertical_rise
    before: 3.0
    above: 1.0
    why: >
      Report Q2.3: "leading to the vehicle increasing its altitude". Below h_min the reference
      is 0.2(h_min - a) + 1 >= 1 m/s, so in the first 3 s the vehicle must rise more than 1 m
      (it stays at the cruise depth with h_min = 1 m).
