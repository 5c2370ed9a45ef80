name: q6
title: "Q6: fixed-base manipulation, vehicle null velocity on top (report Table 6)"
description: >
  Exercise 4.1. Safe waypoint navigation, improved landing, then fixed-base manipulation:
  the non-reactive constraint [0 I6] ydot = 0 at the top of the manipulation action, the tool
  position task (goal: rock centre, wRg = rot(0, pi, pi/2)) below it. The tool task can only use
  the arm: the vehicle stays where it landed while the tool reaches the rock. The landing is the
  Improved Landing v2 of Table 5 (with the distance-to-target task): Table 6 lists the landing
  of Table 4, with which the rock is out of reach (q5-4-no-distance). Nothing limits the joints
  here: the arm reaches the rock with joint 6 slightly beyond its lower limit -1.65 rad, which
  is what Q7 adds the joint-limit task for.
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
  - name: vehicle velocity zero during manipulation
    metric: max_vehicle_speed_settled
    action: manipulation
    below: 0.001
    why: >
      largest |component| of the commanded vehicle velocity [v; w] once the 1 s transition into
      the manipulation action is over: the top-priority equality [0 I6] ydot = 0 fixes it to
      zero (numerically ~1e-12). 1 mm/s fails if anything lets the tool task move the vehicle.
      During the transition the outgoing landing task still descends at <= 0.05 m/s while being
      phased out; that part is bounded by the displacement criterion below.
  - name: vehicle does not move
    metric: vehicle_displacement
    action: manipulation
    below: 0.03
    why: >
      largest distance of the vehicle from where it was when manipulation started, transition
      included: the fading landing descent (0.5 x 0.1 m = 0.05 m/s fading over 1 s) gives at
      most ~2.5 cm; a tool task driving the vehicle towards the 0.17 m away goal would exceed it.
  - name: tool reaches the rock
    metric: final_error
    task: tool
    below: 0.05
    why: >
      distance between the tool and the goal (rock centre) at the end. The tool task converges
      with gain 0.2 (5 s time constant) over the ~33 s of manipulation, so a reachable goal ends
      within millimetres; 5 cm (1/6 of the rock radius) is the grasp tolerance used by every
      ROBUST manipulation scenario. Out of reach (q5-4-no-distance) the error stays above ~0.13 m.
