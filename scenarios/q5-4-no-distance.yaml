name: q5-4-no-distance
title: "Q5.4 without the distance task: after landing the rock is out of the tool's reach"
description: >
  Exercise Q5.4, first half. Safe waypoint navigation and the improved landing of Table 4
  (horizontal attitude, alignment, altitude), then a manipulation action that keeps the landed
  vehicle still (vehicle null velocity, as formalised in Q6) and drives the tool to the rock
  centre pointing down (wRg = rot(0, pi, pi/2)). The vehicle lands where the waypoint put it,
  ~1.73 m (horizontally) from the rock: with the required orientation the closest the arm can
  bring the tool to the rock centre is ~0.13 m (the arm stays stretched), so the goal is not
  reached. The distance-to-target task of q5-4-distance fixes this.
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
  vehicle_null_velocity: {type: vehicle_null_velocity}
  vehicle_position:
    type: vehicle_position
    goal: [10.5, 37.5, -38.0, 0.0, -0.06, 0.5]
  altitude: {type: altitude}
  tool:
    type: tool_position
    goal_position: [12.2025, 37.3748, -39.886]
    goal_rpy: [0.0, 3.141592653589793, 1.5707963267948966]
hierarchy: [minimum_altitude, horizontal_attitude, alignment, vehicle_null_velocity, vehicle_position, altitude, tool]
actions:
  - name: navigation
    tasks: [minimum_altitude, horizontal_attitude, vehicle_position]
    until: {task: vehicle_position, below: 0.05}
  - name: landing
    tasks: [horizontal_attitude, alignment, altitude]
    until: {task: altitude, below: 0.1}
  - name: manipulation
    tasks: [vehicle_null_velocity, tool]
criteria:
  - name: tool moves towards the rock
    metric: error_decrease
    task: tool
    action: manipulation
    above: 0.1
    why: >
      Report Q5.4: "the end-effector moves towards the target" but "stays elongated". The tool
      starts the manipulation 0.31 m from the rock centre and the closest the arm can bring it
      is ~0.13 m: the error must fall by more than 0.1 m. An idle arm (tool gain 0) gives 0.
  - name: landed, then manipulation started
    metric: actions_completed
    above: 1.5
    why: the waypoint and landing triggers must both fire (~9 s and ~17 s) within the horizon.
  - name: rock out of the tool's reach
    metric: final_error
    task: tool
    above: 0.1
    why: >
      distance between the tool and the rock centre at the end. From the landed pose (1.73 m
      horizontally from the rock, arm base 0.42 m below the vehicle origin) an offline
      optimisation of the arm configuration gives at best ~0.13 m with the goal orientation
      (the arm cannot bend its wrist far enough). Above 0.1 m means the goal stayed out of reach;
      a reachable goal ends within millimetres (q5-4-distance).
  - name: vehicle velocity zero during manipulation
    metric: max_vehicle_speed_settled
    action: manipulation
    below: 0.001
    why: >
      the tool cannot simply be brought closer by the vehicle: the null-velocity task holds it
      (see q6); without that the comparison with q5-4-distance would be meaningless.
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
