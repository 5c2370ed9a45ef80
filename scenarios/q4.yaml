name: q4
title: "Q4: safe waypoint navigation, then landing (report Table 3)"
description: >
  Exercise 2.2. Two actions of one unified hierarchy (Table 3). Navigation (minimum altitude,
  horizontal attitude, vehicle position) brings the vehicle from [8.5, 38.5, -36] to the
  waypoint [10.5, 37.5, -38]; its trigger (position error < 5 cm) switches to landing
  (horizontal attitude, altitude), which ends below 0.1 m of altitude. The switch is phased over
  the 1 s transition time: iCAT ramps the entering/leaving tasks' activations (Q4.2), the
  cascaded QP blends the two actions' solutions; either way the command has no step.
  No "level" criterion: the start tilt 0.06 rad is inside the horizontal-attitude band
  and nothing in this landing tilts the vehicle (the altitude task has no angular rows):
  with the horizontal-attitude task removed the tilt stays 0.06 rad all the same
  (measured, cascade), so such a criterion could not fail. No "landed" criterion either:
  the landing trigger is the altitude below 0.1 m, so a completed landing is a landing
  (docs/fidelity.md).
robot: robust
duration: 60.0
quick_duration: 8.0
start:
  eta: [8.5, 38.5, -36.0, 0.0, -0.06, 0.5]
transition_time: 1.0
tasks:
  minimum_altitude: {type: minimum_altitude, h_min: 1.0}
  horizontal_attitude: {type: horizontal_attitude}
  vehicle_position: {type: vehicle_position, goal: [10.5, 37.5, -38.0, 0.0, -0.06, 0.5]}
  altitude: {type: altitude}
hierarchy: [minimum_altitude, horizontal_attitude, vehicle_position, altitude]
actions:
  - name: navigation
    tasks: [minimum_altitude, horizontal_attitude, vehicle_position]
    until: {task: vehicle_position, below: 0.05}
  - name: landing
    tasks: [horizontal_attitude, altitude]
    until: {task: altitude, below: 0.1}
criteria:
  - name: both actions done
    metric: actions_completed
    above: 1.5
    why: >
      the waypoint (2.4 m away, ~9 s) and the landing (2.2 m, ~8 s) must both complete within
      the 60 s horizon.
  - name: smooth switch
    metric: max_command_jump
    action: landing
    below: 0.05
    why: >
      largest step-to-step change of any command component during the landing action, its
      first step (the switch) included. An unphased switch would start the altitude task's
      0.5 m/s (saturated) descent in one step; phasing it over the 1 s raised cosine spreads
      that over 200 steps (<= ~0.004 m/s per step for a linear blend). 0.05 m/s per step, a
      tenth of the abrupt jump, leaves room for iCAT's non-linear response to the ramped
      activations and fails for any switch with a real step.
