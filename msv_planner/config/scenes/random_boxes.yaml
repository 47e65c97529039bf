# Random boxes (paper Fig. "motion planning" a.): the arrowhead (1 m long, 0.7 m wide) crosses a
# field of 45 boxes drawn once at random and stored here: centres uniform in [-4.7, 4.7]^2 (none
# within 1 m of the start and goal positions), sides uniform in [0.3, 0.8] m, yaw uniform in
# [0, pi], numpy default_rng(1) (the first of seeds 1..5 that RRT-Connect solved).
name: random_boxes
description: arrowhead across a field of random boxes
system: arrowhead
bounds: [[-5.0, -5.0], [5.0, 5.0]]
start: [-4.0, -4.0, 0.0]
goal: [4.0, 4.0, 1.5708]
obstacles:
  - {center: [0.111, 4.234], size: [0.372, 0.774], yaw: 0.98}
  - {center: [-0.721, 3.08], size: [0.505, 0.575], yaw: 0.087}
  - {center: [2.383, 0.359], size: [0.465, 0.694], yaw: 0.953}
  - {center: [-0.437, -3.44], size: [0.502, 0.402], yaw: 0.824}
  - {center: [2.353, -2.064], size: [0.543, 0.79], yaw: 3.021}
  - {center: [2.113, 0.388], size: [0.438, 0.38], yaw: 3.047}
  - {center: [0.151, -3.611], size: [0.612, 0.688], yaw: 1.926}
  - {center: [3.923, -4.328], size: [0.564, 0.53], yaw: 0.196}
  - {center: [1.328, 3.315], size: [0.596, 0.43], yaw: 2.639}
  - {center: [0.089, 0.102], size: [0.677, 0.374], yaw: 2.575}
  - {center: [1.723, 2.699], size: [0.396, 0.701], yaw: 0.601}
  - {center: [-3.933, 3.339], size: [0.731, 0.738], yaw: 1.483}
  - {center: [-2.124, -4.633], size: [0.623, 0.66], yaw: 2.625}
  - {center: [-2.05, -2.677], size: [0.62, 0.703], yaw: 3.027}
  - {center: [-3.285, -0.167], size: [0.747, 0.511], yaw: 1.852}
  - {center: [-4.47, 1.631], size: [0.76, 0.713], yaw: 2.782}
  - {center: [1.507, -2.392], size: [0.684, 0.406], yaw: 2.612}
  - {center: [-4.11, 3.06], size: [0.382, 0.488], yaw: 0.995}
  - {center: [1.799, -3.021], size: [0.498, 0.303], yaw: 0.825}
  - {center: [-0.741, -3.704], size: [0.617, 0.49], yaw: 2.279}
  - {center: [1.446, -0.646], size: [0.734, 0.616], yaw: 2.546}
  - {center: [-1.487, 0.41], size: [0.398, 0.798], yaw: 0.764}
  - {center: [-2.285, -4.012], size: [0.429, 0.682], yaw: 2.192}
  - {center: [-3.49, -1.163], size: [0.51, 0.632], yaw: 1.432}
  - {center: [0.813, 3.193], size: [0.663, 0.483], yaw: 1.409}
  - {center: [-1.244, -3.668], size: [0.402, 0.442], yaw: 0.987}
  - {center: [-1.757, 0.721], size: [0.786, 0.687], yaw: 2.485}
  - {center: [2.437, 0.912], size: [0.759, 0.645], yaw: 1.572}
  - {center: [-3.975, -0.109], size: [0.406, 0.366], yaw: 1.59}
  - {center: [2.68, -1.927], size: [0.684, 0.563], yaw: 0.468}
  - {center: [4.371, -0.925], size: [0.448, 0.723], yaw: 0.391}
  - {center: [2.196, -2.934], size: [0.496, 0.416], yaw: 2.643}
  - {center: [-1.033, 4.462], size: [0.613, 0.647], yaw: 1.638}
  - {center: [-1.796, -0.982], size: [0.77, 0.401], yaw: 3.105}
  - {center: [2.428, -1.318], size: [0.621, 0.49], yaw: 1.198}
  - {center: [0.036, -4.543], size: [0.547, 0.786], yaw: 0.897}
  - {center: [2.333, -0.538], size: [0.405, 0.753], yaw: 0.053}
  - {center: [-1.847, 4.691], size: [0.431, 0.725], yaw: 1.903}
  - {center: [2.877, 1.225], size: [0.481, 0.68], yaw: 0.083}
  - {center: [-0.5, -1.205], size: [0.539, 0.364], yaw: 0.699}
  - {center: [0.583, -1.055], size: [0.696, 0.603], yaw: 2.706}
  - {center: [2.184, 0.957], size: [0.444, 0.691], yaw: 0.789}
  - {center: [-3.993, 4.351], size: [0.57, 0.687], yaw: 1.663}
  - {center: [1.049, -4.381], size: [0.393, 0.637], yaw: 1.792}
  - {center: [-3.21, 4.249], size: [0.377, 0.555], yaw: 0.452}
planner:
  # Equal reach for both metrics: one full step moves some vertex 0.52 m on average
  # (python -m msv_planner.experiments.planning --calibrate).
  step_size: {msv: 0.3, riemannian: 0.5}   # msv: m^2 swept; riemannian: m and rad
  goal_bias: 0.05
  resolution: 0.01
  time_limit: 300.0
  max_nodes: 20000
