name: q5-gain-small
title: "Q5.3: very small alignment gain 0.02 -- the vehicle hardly turns and lands misaligned"
description: >
  Exercise Q5.3, third point of the gain sweep (0.5, 0.1, 0.02). With a very small gain
  the misalignment decays with a ~50 s time constant; during the ~7.5 s landing the vehicle
  "does not seem to orient itself at all" (report) and lands with x_v far from the rock.
  q5-bias shows the gain-independent fix.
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
  - name: lands misaligned, hardly turned
    metric: final_error
    task: alignment
    action: landing
    above: 0.45
    why: >
      theta at touchdown. Expected ~0.57 exp(-0.02 x ~7 s) ~ 0.5 rad: less than ~0.12 rad of the
      0.57 rad are corrected, far beyond the 0.17 rad where the x axis leaves the rock. Fails
      if the small gain nevertheless aligned the vehicle.
  - name: moves sideways to align, even with the small gain
    metric: horizontal_displacement
    action: landing
    above: 0.015
    why: >
      Report Q5.3: "regardless of the gain, the vehicle changes its position in order to align
      to the target". The alignment Jacobian's translation part -n^T [d x] P_h wRv / |d|^2 has
      weight 1/|d| per m/s against 1 per rad/s for the yaw, so the minimum-norm answer of either
      solver makes a quarter of the correction (1/|d|^2 / (1 + 1/|d|^2) at |d| = 1.73 m) by
      moving sideways: ~0.07 rad corrected gives 0.25 x 0.07 x 1.73 = 0.03 m of lateral motion.
      The fading navigation task alone drifts the vehicle 0.008 m (alignment gain 0, measured);
      0.015 m lies between the two.
