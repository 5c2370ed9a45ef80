name: q5-4-distance
title: "Q5.4 with the distance-to-target task (report Table 5): the rock is within reach"
description: >
  Exercise Q5.4, the fix (Improved Landing v2, Table 5): a distance-to-target inequality
  task below the alignment keeps the horizontal vehicle->rock distance below r_max = 1.3 m
  (iCAT: active from 1.25 m, reference towards r_goal = 1.25 m; QP: r_dot <= 0.3(1.25 - r)), and
  the landing also waits for it (trigger: altitude < 0.1 m and distance < 1.3 m). The window
  1.2-1.35 m is where, by an offline optimisation of the arm configuration, the tool can reach
  the rock centre pointing down. Then the same manipulation action as q5-4-no-distance (vehicle
  null velocity, tool position) brings the tool onto the rock.
  No joint-rate criterion: the goal is within reach, and every solver, the undamped cascade
  included, keeps the joint rates near 0.2 rad/s (measured, full benchmark), so a 1 rad/s line
  could not fail here; it is kept where the arm does meet a singularity (q5-4-no-distance, q7).
  Deviation from the report (stated): the arm reaches the rock only by taking joint 6 past its
  lower limit -1.65 rad, by 0.05-0.07 rad (nothing limits the joints before Q7); q7 adds the
  joint-limit task, which costs it ~2.5-3 cm of tool error.
robot: robust
duration: 50.0
quick_duration: 4.0
start:
  eta: [8.5, 38.5, -36.0, 0.0, -0.06, 0.5]
transition_time: 1.0
tasks:
  minimum_altitude: {type: minimum_altitude, h_min: 1.0}
  horizontal_attitude: {type: horizontal_attitude}
  alignment: {type: alignment_to_target, target: [12.2025, 37.3748, -39.886]}
  distance:
    type: distance_to_target
    target: [12.2025, 37.3748, -39.886]
    r_goal: 1.25
    r_max: 1.3
    delta: 0.05
    gain: 0.3
  vehicle_null_velocity: {type: vehicle_null_velocity}
  vehicle_position:
    type: vehicle_position
    goal: [10.5, 37.5, -38.0, 0.0, -0.06, 0.5]
  altitude: {type: altitude}
  tool:
    type: tool_position
    goal_position: [12.2025, 37.3748, -39.886]
    goal_rpy: [0.0, 3.141592653589793, 1.5707963267948966]
hierarchy: [minimum_altitude, horizontal_attitude, alignment, distance, vehicle_null_velocity, vehicle_position, altitude, tool]
actions:
  - name: navigation
    tasks: [minimum_altitude, horizontal_attitude, vehicle_position]
    until: {task: vehicle_position, below: 0.05}
  - name: landing
    tasks: [horizontal_attitude, alignment, distance, altitude]
    until: [{task: altitude, below: 0.1}, {task: distance, below: 1.3}]
  - name: manipulation
    tasks: [vehicle_null_velocity, tool]
criteria:
  - name: landed, then manipulation started
    metric: actions_completed
    above: 1.5
    why: the waypoint and landing triggers must both fire (~9 s and ~17 s) within the horizon.
  - name: landed facing the rock
    metric: final_error
    task: alignment
    action: landing
    below: 0.1
    why: >
      as q5: 0.1 rad of misalignment misses the rock centre by < 0.17 m at ~1.3-1.7 m, inside
      the 0.3 m radius.
  - name: tool reaches the rock
    metric: final_error
    task: tool
    below: 0.05
    why: >
      distance between the tool and the goal (rock centre) at the end. The tool task converges
      with gain 0.2 (5 s time constant) over the ~33 s of manipulation, so a reachable goal ends
      within millimetres; 5 cm (1/6 of the rock radius) is the grasp tolerance used by every
      ROBUST manipulation scenario. Out of reach (q5-4-no-distance) the error stays above ~0.13 m.
  - name: landed within the arm's reach
    metric: final_horizontal_error
    task: alignment
    below: 1.35
    why: >
      horizontal distance of the vehicle from the rock (the alignment task's target) at the end
      (the vehicle is still during
      manipulation): the distance task must have brought it inside the reachable window
      (<= 1.35 m) instead of the 1.73 m of the waypoint.
