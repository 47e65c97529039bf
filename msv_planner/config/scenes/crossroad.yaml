# Crossroad (paper Fig. "motion planning" c.): two 0.9 m corridors cross at the origin; the
# arrowhead (1 m long) enters from the left corridor and must turn into the top one.
name: crossroad
description: arrowhead turning at the crossing of two narrow corridors
system: arrowhead
bounds: [[-4.0, -4.0], [4.0, 4.0]]
start: [-3.2, 0.0, 0.0]
goal: [0.0, 3.2, 1.5708]
obstacles:
  - {center: [2.225, 2.225], size: [3.55, 3.55], yaw: 0.0}
  - {center: [-2.225, 2.225], size: [3.55, 3.55], yaw: 0.0}
  - {center: [2.225, -2.225], size: [3.55, 3.55], yaw: 0.0}
  - {center: [-2.225, -2.225], size: [3.55, 3.55], yaw: 0.0}
planner:
  # Equal reach for both metrics: one full step moves some vertex 0.52 m on average
  # (python -m msv_planner.experiments.planning --calibrate).
  step_size: {msv: 0.3, riemannian: 0.5}   # msv: m^2 swept; riemannian: m and rad
  goal_bias: 0.05
  resolution: 0.01
  time_limit: 300.0
  max_nodes: 20000
