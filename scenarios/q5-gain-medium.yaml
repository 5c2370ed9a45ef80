name: q5-gain-medium
title: "Q5.3: alignment gain 0.1 -- aligns too slowly, lands partly turned and misaligned"
description: >
  Exercise Q5.3, second point of the gain sweep (0.5, 0.1, 0.02). Same mission as q5
  with the alignment gain reduced to 0.1: the misalignment now decays with a ~10 s time
  constant, longer than the ~7.5 s landing, and the landing trigger (altitude only) does not
  wait for it. The vehicle turns part of the way and lands with x_v missing the rock.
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
    gain: 0.1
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
  - name: lands misaligned (x_v misses the rock)
    metric: final_error
    task: alignment
    action: landing
    above: 0.2
    why: >
      theta at touchdown. Expected ~0.57 exp(-0.1 x ~7 s) ~ 0.3 rad; beyond
      asin(0.3/1.73) = 0.17 rad the x axis misses the 0.3 m rock entirely, 0.2 rad leaves a small
      margin. Passing means the slow gain did NOT achieve the alignment (the report's
      observation); a fast alignment fails it.
  - name: but has turned part of the way
    metric: final_error
    task: alignment
    action: landing
    below: 0.45
    why: >
      the task is active and does turn the vehicle, only slower: from 0.57 rad it must have
      corrected at least ~0.12 rad (~20 %) by touchdown (0.57 exp(-0.1 x 7) ~ 0.3). Fails if
      the alignment does nothing at all.
