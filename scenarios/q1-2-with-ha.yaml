name: q1-2-with-ha
title: "Q1.2 with horizontal attitude above vehicle position: a compromise, goal attitude not reached"
description: >
  Exercise Q1.2, horizontal attitude enabled with a higher priority than the vehicle position
  task. The goal orientation (0, -pi/2, 0) asks for a tilt of pi/2, the safety task allows about
  0.1 rad: the vehicle reaches the goal position and yaw but stops pitching at the compromise
  where the horizontal attitude task takes over, so the goal attitude is never reached and the
  tilt stays bounded (report Figure 1b).
robot: robust
duration: 30.0
quick_duration: 3.0
start:
  eta: [10.5, 35.5, -36.0, 0.0, 0.0, 1.5707963267948966]
tasks:
  horizontal_attitude: {type: horizontal_attitude}
  vehicle_position:
    type: vehicle_position
    goal: [10.5, 37.5, -38.0, 0.0, -1.5707963267948966, 0.0]
hierarchy: [horizontal_attitude, vehicle_position]
actions:
  - name: navigation
    tasks: [horizontal_attitude, vehicle_position]
criteria:
  - name: goal position reached
    metric: final_error
    task: vehicle_position
    below: 0.01
    why: >
      the horizontal attitude task only constrains the tilt rate (angular rows); the linear
      rows are free, so the position is still reached exactly.
  - name: goal attitude NOT reached
    metric: final_attitude_error
    task: vehicle_position
    above: 1.0
    why: >
      with the tilt held near 0.1 rad the attitude error cannot drop below pi/2 - 0.1 ~ 1.47
      rad; above 1 rad means the vehicle stopped at the compromise (reaching the goal would give
      ~0).
  - name: tilt stays bounded
    metric: max_tilt
    below: 0.15
    why: >
      the safety task is fully active from 0.1 rad (iCAT Inc(0.025, 0.1); QP bound
      d|phi|/dt <= 0.1(0.1 - |phi|)), so the tilt settles at about 0.1 rad; 0.15 rad leaves room
      for the overshoot of the activation ramp and fails if the vehicle pitches towards pi/2.
  - name: horizontal attitude NOT fully met either
    metric: final_error
    task: horizontal_attitude
    above: 0.025
    why: >
      the report's compromise: "neither one is fully satisfied". The horizontal attitude error
      (the tilt |phi|) must end above 0.025 rad, where the task's activation Inc(0.025, 0.1)
      leaves zero: the task is still active, not satisfied. With a level goal (q1) it ends at 0.
