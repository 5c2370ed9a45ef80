name: q5-bias
title: "Q5.3: gain-independent alignment -- the very small gain plus a bias lands aligned"
description: >
  Exercise Q5.3, the gain-independent solution: the reference gets a bias,
  xdot = -(gain theta + bias min(1, theta/bias_width)), here with the very small gain 0.02 of
  q5-gain-small and bias 0.2 rad/s (bias_width 0.05 rad keeps it continuous at theta = 0). The
  bias makes the misalignment decrease at least at 0.2 rad/s until it is within ~0.05 rad,
  whatever the gain: 0.57 rad are corrected in ~3 s, well before the ~7.5 s landing ends. For
  the cascaded QP the bias enters the inequality bound theta_dot <= -(gain(theta - theta_low) +
  bias min(1, theta/bias_width)) the same way.
  No "level" criterion: the start tilt 0.06 rad is inside the horizontal-attitude band
  and nothing in this landing tilts the vehicle (the altitude task has no angular rows;
  the alignment task levels x_v as it turns it towards the rock, final tilt 0.017 rad with
  gain 0.5, 0.055 with gain 0.02 — the horizontal-attitude task plays no part in it), so such a criterion could not fail. No "landed" criterion either:
  the landing trigger is the altitude below 0.1 m, so a completed landing is a landing
  (docs/fidelity.md).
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
    gain: 0.02
    bias: 0.2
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
