name: dexrov-template
title: "DexROV template: the course simulator's example controller (reproduction target)"
description: >
  The DexROV simulator's own example controller, unchanged: one action with the
  manipulability, horizontal-attitude and tool-position tasks in that priority order (iCAT ends
  every step with its damping task), every gain, threshold and iCAT parameter at docs/tasks.md's
  template values, euler-rpy integration. The tool is driven towards 0.6 m above the pipe centre
  (−1.94, 10.66, −31.47), pointing down (goal_rpy [π, 0, 0]), by the vehicle and the arm
  together. With the iCAT solver this run reproduces the course simulator to numerical
  precision (tests/test_templates.py checks it against an independent transcription of the
  course main loop). The goal is 6.3 m away and the tool reference is saturated at 0.2 m/s, so
  the course's 15 s horizon covers about half of the approach: the criteria check that the tool
  closes in at the saturated rate with the vehicle level, not arrival. No criterion on
  manipulability: mu starts at 0.154 and stays above 0.131 even with the manipulability task
  removed (measured, cascade), far from its 0.05 activation, so it could not fail here.
robot: dexrov
duration: 15.0
quick_duration: 3.0
start:
  eta: [-1.9379, 4.3813, -29.8242, 0.0, 0.0, 0.0]
tasks:
  manipulability: {type: manipulability}
  horizontal_attitude: {type: horizontal_attitude}
  tool_position:
    type: tool_position
    goal_position: [-1.94, 10.66, -30.87]
    goal_rpy: [3.141592653589793, 0.0, 0.0]
hierarchy: [manipulability, horizontal_attitude, tool_position]
actions:
  - name: manipulation
    tasks: [manipulability, horizontal_attitude, tool_position]
criteria:
  - name: tool closes in at the saturated rate
    metric: final_error
    task: tool_position
    below: 3.3
    why: >
      The tool starts 6.30 m from its goal (almost all along y) and its linear reference is
      saturated at 0.2 m/s per component, so tracking it for 15 s closes 3.0 m or more (a
      little more once the vehicle yaws and the error is no longer along one axis of <v>): the
      error must end below 6.30 − 3.0 = 3.3 m. A solver that lets a higher task or the damping
      eat the tool motion ends above it.
  - name: vehicle kept nearly level
    metric: max_tilt
    below: 0.1
    why: >
      The horizontal-attitude activation Inc(0.025, 0.1) is fully on at 0.1 rad, so the tilt
      the tool task induces (the vehicle's rotation helps turn the tool) must stay below it.
