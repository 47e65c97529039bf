# Tight obstacles for a two-link arm (paper Fig. "motion planning" e.): a ceiling 1.03 m above the
# base and a floor 0.1 m below it. Stretched out, the arm cannot swing over the top; it must fold
# its elbow (link 2 pointing back toward the base) to pass under the ceiling.
name: arm_tight
description: two-link arm folding under a low ceiling
system: double_pendulum
bounds: [[-2.5, -2.5], [2.5, 2.5]]
start: [3.1416, 0.0]
goal: [0.0, 0.0]
obstacles:
  - {center: [0.0, 1.815], size: [5.2, 1.57], yaw: 0.0}
  - {center: [0.0, -1.35], size: [5.2, 2.5], yaw: 0.0}
planner:
  # Equal reach for both metrics: one full step moves some vertex 0.45 m on average
  # (python -m msv_planner.experiments.planning --calibrate).
  step_size: {msv: 0.33, riemannian: 0.4}   # msv: m^2 swept; riemannian: rad
  goal_bias: 0.05
  resolution: 0.01
  time_limit: 300.0
  max_nodes: 20000
