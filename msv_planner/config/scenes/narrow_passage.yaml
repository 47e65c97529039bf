# Narrow passage (paper Fig. "motion planning" b.): the arrowhead crosses a full-height wall through
# one straight gap. The arrowhead's smallest width is 0.66 m (translating 19.3 deg off its axis),
# its width across its axis 0.70 m: gaps narrower than ~0.66 m are infeasible. The wall is 0.5 m
# thick; in a long tunnel (tunnel_length=2.0) the MSV advantage is smaller, since MSV geodesics
# drift sideways while they rotate (see msv_planner/experiments/narrow_passage.py --length).
name: narrow_passage
description: arrowhead through a narrow gap in a full-height wall
system: arrowhead
bounds: [[-4.0, -3.0], [4.0, 3.0]]      # workspace [[x_min, y_min], [x_max, y_max]] (m)
start: [-2.5, 0.0, 1.5708]              # [x (m), y (m), theta (rad)]
goal: [2.5, 0.0, -1.5708]
tunnel:                                  # expanded into two wall boxes
  center: [0.0, 0.0]                     # m
  width: 0.8                             # m; load_scene("narrow_passage", tunnel_width=...)
  length: 0.5                            # m, wall thickness along x (tunnel_length=...)
obstacles: []                            # boxes: {center: [x, y], size: [sx, sy], yaw: rad}
planner:
  # Equal reach for both metrics: one full step moves some vertex 0.52 m on average
  # (python -m msv_planner.experiments.planning --calibrate).
  step_size: {msv: 0.3, riemannian: 0.5}   # msv: m^2 swept; riemannian: m and rad
  goal_bias: 0.05
  resolution: 0.01                       # m of vertex motion between collision checks
  time_limit: 300.0                      # s
  max_nodes: 20000
