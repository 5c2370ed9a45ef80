name: robust-template
title: "ROBUST template: the course simulator's example controller (reproduction target)"
description: >
  The ROBUST simulator's own example controller, unchanged: one action with the manipulability,
  horizontal-attitude and tool-position tasks in that priority order (iCAT adds its final
  damping task), every gain, threshold and iCAT parameter at docs/tasks.md's template values, euler-rpy
  integration. The tool is driven to the rock centre (12.2025, 37.3748, -39.886) pointing down
  (goal_rpy [0, pi, pi/2]) by the vehicle and the arm together, from the start
  [8.5, 38.5, -36, 0, -0.06, 0.5], for the course's 10 s. With the iCAT solver this run must
  reproduce the course simulator to numerical precision.
  No criterion on manipulability: mu starts at 0.117 and stays above 0.104 even with the
  manipulability task removed (measured, cascade), far from its 0.05 activation, so such a
  criterion could not fail here (docs/fidelity.md).
robot: robust
duration: 10.0
quick_duration: 2.0
start:
  eta: [8.5, 38.5, -36.0, 0.0, -0.06, 0.5]
tasks:
  manipulability: {type: manipulability}
  horizontal_attitude: {type: horizontal_attitude}
  tool_position:
    type: tool_position
    goal_position: [12.2025, 37.3748, -39.886]
    goal_rpy: [0.0, 3.141592653589793, 1.5707963267948966]
hierarchy: [manipulability, horizontal_attitude, tool_position]
actions:
  - name: manipulation
    tasks: [manipulability, horizontal_attitude, tool_position]
criteria:
  - name: tool approaches the rock at the saturated rate
    metric: final_error
    task: tool_position
    below: 3.26
    why: >
      the tool starts 5.26 m from the rock centre; its reference is saturated at 0.2 m/s on the
      largest component, so an executed tool task closes at least 0.2 m/s along the error, i.e.
      >= 2 m in the 10 s: the final error must be below 5.26 - 2 = 3.26 m (the course's 10 s do
      not suffice to reach the rock; that is the template's setting, not a failure).
  - name: stays level
    metric: max_tilt
    below: 0.1
    why: >
      the horizontal attitude task is above the tool task: the tilt may not exceed its 0.1 rad
      tolerance (full iCAT activation / QP bound) even though the tool task pulls the vehicle
      down and forward; the start tilt is 0.06 rad.
