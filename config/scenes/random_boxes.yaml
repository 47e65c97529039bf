# Random boxes (paper Fig. "motion planning" a.): the arrowhead crosses a field of boxes drawn at
# random once (30 boxes, sides 0.5-1.2 m, seed 7 of a uniform generator) and stored here.
name: random_boxes
description: arrowhead across a field of random boxes
system: arrowhead
bounds: [[-5.0, -5.0], [5.0, 5.0]]
start: [-4.0, -4.0, 0.0]
goal: [4.0, 4.0, 1.5708]
obstacles:
  - {center: [1.151, 3.654], size: [1.043, 0.658], yaw: 0.943}
  - {center: [3.437, -4.552], size: [1.075, 1.058], yaw: 1.47}
  - {center: [-1.812, -2.038], size: [0.678, 0.812], yaw: 1.585}
  - {center: [0.492, 4.559], size: [1.055, 0.936], yaw: 3.107}
  - {center: [-2.619, -3.126], size: [0.929, 0.531], yaw: 0.112}
  - {center: [0.137, -0.311], size: [1.142, 0.94], yaw: 1.615}
  - {center: [-0.029, -2.323], size: [0.508, 0.635], yaw: 2.174}
  - {center: [-2.754, -1.2], size: [0.503, 1.081], yaw: 0.485}
  - {center: [-2.138, 3.499], size: [0.857, 1.093], yaw: 2.01}
  - {center: [2.224, -3.758], size: [0.879, 0.855], yaw: 2.737}
  - {center: [-1.276, 0.903], size: [0.541, 0.771], yaw: 1.015}
  - {center: [-3.218, 2.91], size: [0.766, 1.185], yaw: 1.854}
  - {center: [0.967, 1.27], size: [0.974, 0.606], yaw: 1.383}
  - {center: [-2.396, -0.897], size: [0.568, 1.177], yaw: 0.675}
  - {center: [1.58, -1.836], size: [1.112, 0.964], yaw: 0.413}
  - {center: [3.716, 0.641], size: [0.602, 0.635], yaw: 2.915}
  - {center: [0.481, -2.939], size: [1.119, 0.949], yaw: 1.79}
  - {center: [-1.138, -0.819], size: [0.668, 0.527], yaw: 2.753}
  - {center: [-0.297, 0.438], size: [0.726, 1.026], yaw: 0.079}
  - {center: [-1.176, -4.321], size: [0.586, 1.177], yaw: 2.066}
  - {center: [-0.66, 0.218], size: [1.111, 0.741], yaw: 1.854}
  - {center: [1.69, -1.33], size: [0.863, 1.036], yaw: 2.856}
  - {center: [-3.21, 3.987], size: [0.504, 1.027], yaw: 2.546}
  - {center: [-3.342, -0.746], size: [1.071, 0.51], yaw: 1.974}
  - {center: [2.696, 0.12], size: [1.008, 0.658], yaw: 0.624}
  - {center: [-1.259, -2.949], size: [0.742, 1.164], yaw: 1.801}
  - {center: [-1.471, -2.102], size: [1.166, 0.811], yaw: 3.08}
  - {center: [0.143, 0.195], size: [1.128, 1.02], yaw: 1.824}
  - {center: [-0.675, 3.479], size: [0.788, 1.146], yaw: 0.216}
  - {center: [-0.644, 0.18], size: [1.166, 0.676], yaw: 2.532}

planner:
  step_size: {msv: 0.3, riemannian: 0.5}
  goal_bias: 0.05
  resolution: 0.02
  time_limit: 120.0
  max_nodes: 20000
