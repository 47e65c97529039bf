# Narrow passage (paper Fig. "motion planning" b.): the arrowhead crosses a wall through one
# straight tunnel. The arrowhead's smallest width is 0.66 m (edge-on, tilted 19.3 deg), its width
# along its axis 0.70 m: tunnels narrower than ~0.66 m are infeasible.
name: narrow_passage
description: arrowhead through a straight tunnel in a full-height wall
system: arrowhead
bounds: [[-4.0, -3.0], [4.0, 3.0]]      # workspace [[x_min, y_min], [x_max, y_max]] (m)
start: [-2.5, 0.0, 1.5708]              # [x (m), y (m), theta (rad)]
goal: [2.5, 0.0, -1.5708]
tunnel:                                  # expanded into two wall boxes
  center: [0.0, 0.0]                     # m
  width: 0.8                             # m; load_scene("narrow_passage", tunnel_width=...)
  length: 2.0                            # m, along x
obstacles: []                            # boxes: {center: [x, y], size: [sx, sy], yaw: rad}
planner:
  step_size: {msv: 0.3, riemannian: 0.5}   # msv: m^2 of swept area; riemannian: m and rad
  goal_bias: 0.05
  resolution: 0.02                       # m of vertex motion between collision checks
  time_limit: 120.0                      # s
  max_nodes: 20000
