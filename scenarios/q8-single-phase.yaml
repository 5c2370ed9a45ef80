name: q8-single-phase
title: "Q8.2: floating manipulation from the very beginning (single action, DexROV)"
description: >
  The floating-manipulation action of Table 8 (horizontal attitude, joint limits, dexterity,
  tool position) from the start, with no navigation phase: the tool task pulls the tool 6.3 m
  towards its goal and the solver distributes that motion over the vehicle and the arm at once.
  As the report (Q8.2) says, the arm moves during the transit (it reaches out in the direction
  of travel, towards its joint limits, losing dexterity) and its motion drives the vehicle,
  which tilts: the horizontal-attitude objective is no longer fully met. The approach is also
  slower than in q8, since the whole transit runs at the tool saturation (0.2 m/s) instead of
  the vehicle's (0.5 m/s). Same start, goal, tasks and horizon as q8, for the comparison.
robot: dexrov
duration: 45.0
quick_duration: 3.0
start:
  eta: [-1.9379, 4.3813, -29.8242, 0.0, 0.0, 0.0]
tasks:
  horizontal_attitude: {type: horizontal_attitude}
  joint_limits: {type: joint_limits}
  dexterity: {type: manipulability}
  tool_position:
    type: tool_position
    goal_position: [-1.94, 10.66, -30.87]
    goal_rpy: [3.141592653589793, 0.0, 0.0]
hierarchy: [horizontal_attitude, joint_limits, dexterity, tool_position]
actions:
  - name: manipulation
    tasks: [horizontal_attitude, joint_limits, dexterity, tool_position]
criteria:
  - name: vehicle tilts during the transit
    metric: max_tilt
    before: 15.0
    above: 0.025
    why: >
      Q8.2: with the arm acting from the start, horizontal attitude is not fully satisfied.
      In the first 15 s the tool is still more than 3 m from its goal (transit); the tilt must
      exceed 0.025 rad, the level below which the attitude objective counts as met (its iCAT
      activation Inc(0.025, 0.1) is zero there). In q8 the same transit has zero tilt.
  - name: arm moves during the transit
    metric: joint_travel
    before: 15.0
    above: 0.1
    why: >
      Q8.2: the arm moves during the translation. Some joint must travel more than 0.1 rad in
      the first 15 s; in q8 the arm does not move at all while navigating (< 0.001 rad).
  - name: dexterity lost on the way
    metric: min_manipulability
    baseline: q8
    below: 0.0
    why: >
      Reaching out during the transit stretches the arm: the smallest manipulability of the run
      minus q8's (the same mission with the navigation phase first, same solver and horizon)
      must be negative. Without the transit phase difference (q8 against itself) it is 0.
