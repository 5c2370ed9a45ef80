name: q7
title: "Q7: fixed-base manipulation within the joint limits (report Table 7)"
description: >
  Exercise 4.2. As Q6 with the joint-limit task (iCAT: active within delta of a limit,
  reference towards mid-range; QP: the same band, docs/fidelity.md) between the vehicle null
  velocity and the tool task in the manipulation action. In Q6 the arm reaches the rock with
  joint 6 beyond its lower limit -1.65 rad; here the limit wins over the tool task, which ends
  as close as the limits allow: an offline optimisation at the landed pose (vehicle origin
  ~0.07 m above the floor) gives ~2 cm with every joint at or inside its limit, ~4 cm with
  0.05 rad of margin.
  Deviations from the report (stated): the landing is the Improved Landing v2 of Table 5 (with
  the distance-to-target task), not Table 7's, with which the rock is out of reach
  (q5-4-no-distance); and the activation band delta is 0.05 rad, not the default 0.1 (the
  report gives none; the author's code uses one band of 0.5 rad on the smallest margin of all
  joints): a joint inside the band is pushed towards mid-range, and with 0.1 rad iCAT held
  joint 6 ~0.075 rad inside its limit and the tool ~4.4 cm from the goal, just inside the 5 cm
  grasp tolerance; 0.05 rad halves the margin it keeps.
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
  joint_limits:
    type: joint_limits
    gain: 0.5
    delta: 0.05
  vehicle_position:
    type: vehicle_position
    goal: [10.5, 37.5, -38.0, 0.0, -0.06, 0.5]
  altitude: {type: altitude}
  tool:
    type: tool_position
    goal_position: [12.2025, 37.3748, -39.886]
    goal_rpy: [0.0, 3.141592653589793, 1.5707963267948966]
hierarchy: [vehicle_null_velocity, minimum_altitude, horizontal_attitude, joint_limits, alignment, distance, vehicle_position, altitude, tool]
actions:
  - name: navigation
    tasks: [minimum_altitude, horizontal_attitude, vehicle_position]
    until: {task: vehicle_position, below: 0.05}
  - name: landing
    tasks: [horizontal_attitude, alignment, distance, altitude]
    until: [{task: altitude, below: 0.1}, {task: distance, below: 1.3}]
  - name: manipulation
    tasks: [vehicle_null_velocity, joint_limits, tool]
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
  - name: every joint within its limits
    metric: joint_limit_margin
    above: 0.0
    why: >
      smallest distance of any joint to its limit over the whole run (rad): above 0 means no
      joint ever left [jlmin, jlmax]. Q6, without the task, goes 0.05-0.07 rad past joint 6's lower
      limit.
  - name: arm joint rates stay physical
    metric: max_joint_speed
    action: manipulation
    below: 1.0
    why: >
      largest commanded joint rate during manipulation (rad/s). The tool reference is saturated
      at 0.2 m/s and 0.2 rad/s; away from singularities the arm follows it with joint rates of a
      few tenths of a rad/s (~0.2 observed), and the report describes the unreachable case as
      the arm staying stretched towards the rock. 1 rad/s fails a solution that blows up near a
      kinematic singularity (joint rates ~ 1/sigma).
