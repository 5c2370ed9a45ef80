name: q9
title: "Q9: Q8 plus the preferred arm shape at the bottom (report Table 9, DexROV)"
description: >
  Table 9: the two actions of q8 with the optimisation objective "preferred arm shape" added at
  the bottom of the floating-manipulation action, as the report defines it (Q9, Q9.2) and its
  author's code implements it: all seven joints, J = [I7 0], reference 0.2(q_pas - q), q_pas =
  [-0.0031, 1.2586, 0.0128, -1.2460, 0, 0, 0] (InitUVMS.m `uvms.pas`, ComputeTaskReferences.m).
  Safe waypoint navigation brings the vehicle 1.6 m above the tool goal; floating manipulation
  places the tool, pointing down, 0.6 m above the pipe, with the remaining redundancy spent on
  the shape. Report Q9.3: the shape task keeps the manipulability higher than without it (q8 is
  the same mission without it) and changes the vehicle's path.
  NOT REPRODUCED in this model (measured, full horizon): the smallest manipulability during
  manipulation is 0.075 with the shape task against 0.114 in q8 (both solvers; at 30 s 0.087
  against 0.130), so the comparison criterion fails for every solver and the exercise is not
  counted as a pass. Why: q_pas ends with q5 = q6 = q7 = 0, a straight wrist whose joints 5 and 7
  are aligned, i.e. the wrist singularity; holding it costs dexterity. The course template's
  four-joint shape lowers it further (0.056, cascade). With the author's dexterity task instead
  (always active, Dec(0, 1) on mu, reference 0.2(1 - mu)), iCAT keeps mu >= 0.154 in both
  missions (final 0.1914 with the shape task, 0.1907 without) but then misses the shape
  (1.9 rad) and the tool (0.15 m): the report's Figure 3 is not reproduced either way.
  The vehicle's path does change (report Q9.3): it ends 0.65 m from where q8's ends.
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
  preferred_shape:  # report Q9/Q9.2 and the author's uvms.pas: all seven joints, gain 0.2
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
  - name: arm brought to the preferred shape
    metric: final_error
    task: preferred_shape
    below: 0.05
    why: >
      The seven-joint shape starts 1.49 rad away (the start wrist q5..q7 = 0.014, -1.49, 0.014
      against the report's 0, 0, 0). The tool takes 6 of the 13 velocities and the horizontal
      attitude one more while the vehicle is tilted beyond 0.025 rad, so the bottom task cannot
      be met exactly; ending within 0.05 rad (3 % of the start error) says it converged as far as
      the redundancy allows. With the shape gain at 0 it stays at 1.49 rad.
  - name: manipulability kept higher with the shape task
    metric: min_manipulability
    action: manipulation
    baseline: q8
    above: 0.0
    why: >
      Report Q9.3, tested as the report states it, a comparison: the smallest manipulability
      during floating manipulation with the shape task minus the same in q8 (the same mission
      without it), same solver and horizon. Above 0 means the shape task kept the arm more
      dexterous.
