# Random cluttered environment for a two-link arm (paper Fig. "motion planning" d.): 10 small boxes
# drawn at random once (sides 0.15-0.35 m, centres 1.15-2.3 m from the base, seed 11) and stored here.
# The arm: two 1 m links of width 0.1 m, base at the origin, joint angles in rad.
name: arm_cluttered
description: two-link arm among random small boxes
system: double_pendulum
bounds: [[-2.5, -2.5], [2.5, 2.5]]
start: [0.5, 0.5]
goal: [-1.7, 0.5]
obstacles:
  - {center: [-1.709, -0.003], size: [0.27, 0.156], yaw: 0.465}
  - {center: [-1.034, -1.665], size: [0.308, 0.284], yaw: 1.61}
  - {center: [1.457, 0.226], size: [0.346, 0.191], yaw: 1.74}
  - {center: [0.421, -1.218], size: [0.31, 0.323], yaw: 0.405}
  - {center: [-0.322, -1.621], size: [0.285, 0.19], yaw: 2.832}
  - {center: [-1.376, -0.71], size: [0.244, 0.331], yaw: 2.191}
  - {center: [1.591, 0.404], size: [0.212, 0.213], yaw: 0.28}
  - {center: [1.56, -0.155], size: [0.175, 0.298], yaw: 0.615}
  - {center: [-2.015, 0.453], size: [0.329, 0.155], yaw: 2.529}
  - {center: [1.623, -1.301], size: [0.213, 0.202], yaw: 3.073}

planner:
  # Equal reach for both metrics: one full step moves some vertex 0.45 m on average
  # (python -m msv_planner.experiments.planning --calibrate).
  step_size: {msv: 0.33, riemannian: 0.4}   # msv: m^2 swept; riemannian: rad
  goal_bias: 0.05
  resolution: 0.01
  time_limit: 300.0
  max_nodes: 20000
