name: q10-small
title: "Q10: parallel arm–vehicle coordination under a small disturbance (G = 0.2 m/s, DexROV)"
description: >
  The Q9 mission (Table 9) with the parallel arm–vehicle coordination scheme: every step solves
  the hierarchy once for the vehicle velocity ν, then again with the vehicle velocity fixed to
  the measured one (ν plus the disturbance) on top, and applies that solve's joint rates. A
  sinusoidal linear velocity disturbance G·sin(2π f t) along the world direction [1, 1, 0]/√2
  (G = 0.2 m/s, f = 0.2 Hz) acts on the vehicle for the whole mission; it carries the vehicle
  back and forth by 2G/(2πf) ≈ 0.32 m peak to peak. Once the tool has reached its goal the
  arm absorbs that motion and the tool stays nearly still (report Q10.2). Compare q10-large.
coordination: {amplitude: 0.2, frequency: 0.2, direction: [1.0, 1.0, 0.0]}
robot: dexrov
duration: 50.0
quick_duration: 3.0
start:
  eta: [-1.9379, 4.3813, -29.8242, 0.0, 0.0, 0.0]
transition_time: 1.0
tasks:
  horizontal_attitude: {type: horizontal_attitude}
  joint_limits: {type: joint_limits}
  dexterity: {type: manipulability}
  vehicle_position:
    type: vehicle_position
    goal: [-1.94, 10.66, -29.27, 0.0, 0.0, 0.0]
  preferred_shape:  # as q9: report Q9.2 and the author's uvms.pas, all seven joints
    type: preferred_arm_shape
    gain: 0.2
    q_pref: [-0.0031, 1.2586, 0.0128, -1.2460, 0.0, 0.0, 0.0]
  tool_position:
    type: tool_position
    goal_position: [-1.94, 10.66, -30.87]
    goal_rpy: [3.141592653589793, 0.0, 0.0]
hierarchy:
  [horizontal_attitude, joint_limits, dexterity, vehicle_position, tool_position, preferred_shape]
actions:
  - name: navigation
    tasks: [horizontal_attitude, vehicle_position]
    until: {task: vehicle_position, below: 0.05}
  - name: manipulation
    tasks: [horizontal_attitude, joint_limits, dexterity, tool_position, preferred_shape]
criteria:
  - name: waypoint reached, manipulation started
    metric: actions_completed
    above: 0.5
    why: >
      The disturbance also shakes the vehicle during navigation, but it is a pure sinusoid
      along one line: the position error oscillates through zero and the 5 cm trigger fires.
  - name: tool nearly still under the disturbance
    metric: tool_position_spread
    after: 35.0
    below: 0.02
    why: >
      The tool is at its goal by ≈35 s (≈18 s of convergence after the switch at ≈16 s, as in
      q9); over the last 15 s (three disturbance periods) the vehicle is carried ±0.16 m, and
      the coordination must hold the tool within 2 cm of its mean position (rejecting ≥ 88 % of
      the vehicle motion). q10-large asserts that the same bound is exceeded at G = 1 m/s.
  - name: tool stays at its goal
    metric: max_error
    task: tool_position
    after: 35.0
    below: 0.02
    why: >
      Held still is not enough: the tool must also stay within 2 cm of the goal itself.
  - name: arm joint rates stay physical
    metric: max_joint_speed
    action: manipulation
    below: 1.0
    why: >
      Report Q10.2 shows the arm velocities absorbing the disturbance: the vehicle is carried at
      up to 0.2 m/s, which a dexterous arm compensates with joint rates of a few tenths of a
      rad/s. 1 rad/s is the bound of the ROBUST manipulation missions; a spike beyond it means
      the arm went through a near-singular configuration to hold the tool.
