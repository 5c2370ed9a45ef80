name: q8
title: "Q8: safe waypoint navigation, then floating manipulation (report Table 8, DexROV)"
description: >
  Two actions of one unified hierarchy (Table 8: horizontal attitude, joint limits, dexterity,
  vehicle position, tool position). Safe waypoint navigation (horizontal attitude, vehicle
  position) brings the level vehicle, arm folded, to 1.6 m above the tool goal: the arm hangs
  1.42 m below the vehicle origin, so the tool arrives just above its goal (0.6 m above the
  pipe, pointing down). When the vehicle is within 5 cm of the waypoint the mission switches,
  over 1 s, to floating manipulation (horizontal attitude, joint limits, dexterity, tool
  position), which turns the tool down and places it with the arm and small vehicle motions.
  Compare with q8-single-phase (floating manipulation from the start) and q9 (with the
  preferred arm shape). No criterion on the manipulability here: the dexterity task only acts
  below 0.05 and mu stays above 0.11 (measured), so a fixed line could not fail; q9 compares its
  manipulability with this mission's instead (docs/fidelity.md).
robot: dexrov
duration: 45.0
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
  tool_position:
    type: tool_position
    goal_position: [-1.94, 10.66, -30.87]
    goal_rpy: [3.141592653589793, 0.0, 0.0]
hierarchy: [horizontal_attitude, joint_limits, dexterity, vehicle_position, tool_position]
actions:
  - name: navigation
    tasks: [horizontal_attitude, vehicle_position]
    until: {task: vehicle_position, below: 0.05}
  - name: manipulation
    tasks: [horizontal_attitude, joint_limits, dexterity, tool_position]
criteria:
  - name: waypoint reached, manipulation started
    metric: actions_completed
    above: 0.5
    why: >
      The navigation trigger (vehicle within 5 cm of the waypoint) must fire: 6.3 m at the
      0.5 m/s saturation plus the exponential tail of gain 0.5 take about 17 s.
  - name: vehicle level during navigation
    metric: max_tilt
    action: navigation
    below: 0.01
    why: >
      Only vehicle tasks act during navigation, with a level goal attitude and the
      horizontal-attitude task on top: nothing may tilt the vehicle (ideally 0; 0.01 rad ≈
      0.6° leaves room for round-off only).
  - name: arm still during navigation
    metric: joint_travel
    action: navigation
    below: 0.001
    why: >
      No navigation task uses the joints, so the minimum-norm / damping part of either solver
      must leave the arm folded during the transit (the point of Q8.2).
  - name: tool reaches the goal
    metric: final_error
    task: tool_position
    below: 0.01
    why: >
      After the switch (≈17 s) the tool starts ≈0.2 m from its goal and converges with gain
      0.2 (time constant 5 s); 28 s later the error is ~1 mm, so 1 cm is a clear pass/fail
      line for a manipulation that completed.
  - name: vehicle never beyond the attitude bound
    metric: max_tilt
    below: 0.1
    why: >
      During manipulation the tool task may use some vehicle rotation; horizontal attitude (on
      top) bounds it at 0.1 rad (iCAT activation fully on at 0.1, QP damper limit 0.1).
