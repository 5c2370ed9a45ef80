name: q10-large
title: "Q10.3: parallel arm–vehicle coordination under a large disturbance (G = 1 m/s, DexROV)"
description: >
  q10-small with the disturbance amplitude raised to G = 1 m/s (f = 0.2 Hz, world direction
  [1, 1, 0]/√2). The vehicle is now carried 2G/(2πf) ≈ 1.6 m peak to peak, beyond what the arm
  can absorb around the tool goal: the end-effector position varies, the arm reaching for the
  goal when the vehicle comes near it (report Q10.3). The criteria assert this degradation.
  Report Q10.3 also says that raising the end-effector saturation does not help and that the
  error lies along the disturbance axis. Measured (cascade, after 35 s): with the tool
  saturation raised from 0.2 to 1.0 the tool spread grows from 0.25 to 0.32 m instead of
  shrinking, and 60 % (63 % with 1.0) of the tool position's variance lies along the
  disturbance direction [1, 1, 0]/sqrt(2), against 1/3 for an isotropic spread and 3 % in
  q10-small (metric tool_spread_share_along_disturbance; a note, not a criterion: the share is
  a majority, not a clear-cut line).
coordination: {amplitude: 1.0, frequency: 0.2, direction: [1.0, 1.0, 0.0]}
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
  - name: tool no longer held still
    metric: tool_position_spread
    after: 35.0
    above: 0.1
    why: >
      Report Q10.3: with a too large disturbance the tool position becomes variable. Were the
      tool still held, its spread would grow at most in proportion to the disturbance: five
      times q10-small's 2 cm bound is 0.1 m. Above it, the arm no longer absorbs the vehicle's
      ±0.8 m excursion along the disturbance.
