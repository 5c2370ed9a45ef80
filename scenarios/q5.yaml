name: q5
title: "Q5: improved landing aligned to the rock (report Table 4), alignment gain 0.5"
description: >
  Exercise 3.1 (Q5.1). Safe waypoint navigation to [10.5, 37.5, -38], then the improved
  landing: horizontal attitude, alignment to target, altitude. The alignment task turns x_v
  towards the horizontal projection of the vehicle->rock vector; its Jacobian (Q5.2) includes
  the translation coupling -[d x]/|d|^2, so the vehicle both yaws and moves sideways to align.
  At the waypoint x_v is 0.57 rad off the rock direction; with the default gain 0.5 the
  misalignment decays with a ~2 s time constant while the vehicle descends (~7.5 s), and it lands
  facing the rock. This is the first point of the gain sweep (q5-gain-medium, q5-gain-small).
  No "level" criterion: the start tilt 0.06 rad is inside the horizontal-attitude band
  and nothing in this landing tilts the vehicle (the altitude task has no angular rows;
  the alignment task levels x_v as it turns it towards the rock, final tilt 0.017 rad with
  gain 0.5, 0.055 with gain 0.02 — the horizontal-attitude task plays no part in it), so such a criterion could not fail. No "landed" criterion either:
  the landing trigger is the altitude below 0.1 m, so a completed landing is a landing
  (docs/fidelity.md).
  Report Q5.1 says the vehicle "first aligns itself in terms of position, then in orientation",
  the descent starting at the same time. Not reproduced, and not asserted: in both solvers the
  alignment and the altitude tasks enter the landing together (phased in over the same 1 s)
  and act at once — after the switch the lateral speed, the yaw rate and the descent rate reach
  half their peak within 0.44-0.51 s (cascade; iCAT 0.60-0.74 s) and peak together at the end
  of the transition (0.10 m/s, 0.17 rad/s, 0.5 m/s; measured, docs/fidelity.md).
robot: robust
duration: 40.0
quick_duration: 4.0
start:
  eta: [8.5, 38.5, -36.0, 0.0, -0.06, 0.5]
transition_time: 1.0
tasks:
  minimum_altitude: {type: minimum_altitude, h_min: 1.0}
  horizontal_attitude: {type: horizontal_attitude}
  alignment:
    type: alignment_to_target
    target: [12.2025, 37.3748, -39.886]
    gain: 0.5
    bias: 0.0
  vehicle_position:
    type: vehicle_position
    goal: [10.5, 37.5, -38.0, 0.0, -0.06, 0.5]
  altitude: {type: altitude}
hierarchy: [minimum_altitude, horizontal_attitude, alignment, vehicle_position, altitude]
actions:
  - name: navigation
    tasks: [minimum_altitude, horizontal_attitude, vehicle_position]
    until: {task: vehicle_position, below: 0.05}
  - name: landing
    tasks: [horizontal_attitude, alignment, altitude]
    until: {task: altitude, below: 0.1}
criteria:
  - name: both actions done
    metric: actions_completed
    above: 1.5
    why: >
      the waypoint trigger (position error < 5 cm, ~9 s) and the landing trigger (altitude
      < 0.1 m, ~8 s later) must both fire within the 40 s horizon.
  - name: x_v points at the rock at touchdown
    metric: final_error
    task: alignment
    action: landing
    below: 0.1
    why: >
      the alignment error theta (angle between x_v and the horizontal vehicle->rock direction)
      at the last landing step. The vehicle lands ~1.73 m from the rock centre; 0.1 rad misses
      the centre by 1.73 sin(0.1) = 0.17 m, well inside the 0.3 m rock radius (the axis would
      leave the rock beyond asin(0.3/1.73) = 0.17 rad). Starting from 0.57 rad, a missing or
      too slow alignment fails this.
