# UR5 on a table, reaching from one side of a low wall to the other (issue 6). Base at the origin,
# z up; the table top is 1 cm below the base. The straight joint-space line from start to goal
# swings the arm through the wall; free paths lift the forearm over it, under the overhead shelf,
# or fold the arm and swing it behind the base past the pillar.
name: ur5_boxes
description: UR5 reaching over a low wall, under a shelf, with a pillar behind
system: ur5
bounds: [[-1.2, -1.2, -0.05], [1.2, 1.2, 1.4]]
start: [0.9, -1.0, 1.7, -2.27, -1.5708, 0.0]
goal: [-0.9, -1.0, 1.7, -2.27, -1.5708, 0.0]
# Plan within +-pi of every joint (the UR5 allows +-2 pi; q and q + 2 pi are different joint
# states, so the planner must not wind the cables up), as MoveIt's planning joint limits do.
joint_range: [[-3.1416, -3.1416, -3.1416, -3.1416, -3.1416, -3.1416],
              [3.1416, 3.1416, 3.1416, 3.1416, 3.1416, 3.1416]]
obstacles:
  - {center: [0.0, 0.0, -0.06], size: [2.2, 2.2, 0.1]}          # table top at z = -0.01
  - {center: [0.6, 0.05, 0.225], size: [0.7, 0.06, 0.45]}       # low wall between start and goal
  - {center: [0.6, 0.05, 1.0], size: [0.6, 0.6, 0.1]}           # overhead shelf
  - {center: [-0.45, 0.0, 0.4], size: [0.15, 0.6, 0.8]}         # pillar behind the base
planner:
  # Equal reach for both metrics: one full step moves some vertex 0.30 m on average
  # (python -m msv_planner.experiments.planning --scenes ur5_boxes --calibrate).
  step_size: {msv: 0.022, riemannian: 0.75}   # msv: m^3 swept; riemannian: rad
  goal_bias: 0.05
  resolution: 0.01
  time_limit: 120.0
  max_nodes: 20000
