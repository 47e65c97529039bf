# Parameters of the msv_planner node (msv_planner/ros/parameters.py documents each one).
# Start: msv_planner_node --ros-args --params-file config/msv_planner.yaml
msv_planner:
  ros__parameters:
    # Built-in names (msv_planner.systems.BUILTIN_SYSTEMS) or URDF paths (package://pkg/... works).
    models: [rod, arrowhead, bracket, polygon64, rod3d, double_pendulum, triple_pendulum, ur5]
    default_model: rod
    default_metric: msv          # msv | riemannian
    frame_id: map

    geodesic:
      steps: 20                  # segments M of a discrete geodesic
      max_steps: 200             # largest steps a request may ask for
      perturbations: -1          # MSV solver: random guesses per lift (-1: its default, 0; 3D arms 2)
      refine: -1                 # MSV solver: extra candidates refined (-1: its default, 1)
      seed: 0

    planner:
      max_timeout: 300.0         # s, largest time limit a goal may ask for (goals must set one)
      max_nodes_limit: 200000    # largest tree size limit a goal may ask for (goals must set one)
      shortcut_attempts: 100     # shortcut attempts on each found plan (0: the tree's path as found)
      geodesic_shortcut_attempts: 0  # then along solved geodesics (ur5: ~0.5 s each, 9-14 % less
                                     # sweep, but curved: trajectories stop at every row, 6 s -> 45 s)
      goal_memory: true          # RRT: each node steps toward the goal once (false: textbook RRT)
      edge_deviation: 0.03       # m: a tabulated msv edge colliding by less is solved and re-checked
      # Scene-less goals only (a scene brings its own step size, goal bias and resolution):
      step_size:
        msv: 0.25                # m^2 of swept area per RRT extension (planar models)
        msv_spatial: 0.022       # m^3 of swept volume per RRT extension (ur5: ~0.3 m of motion)
        riemannian: 0.5          # m and rad per RRT extension
      goal_bias: 0.05            # probability of sampling the goal
      resolution: 0.01           # m of vertex motion between checks (clearance margin: just over half)
      workspace: [-5.0, -5.0, 5.0, 5.0]   # [x_min, y_min, x_max, y_max] (m)
      workspace_z: [-5.0, 5.0]   # [z_min, z_max] (m), spatial models (ur5) only
      # d' tables ranking tree nodes under msv: default (~1 min to build per model, cached in
      # ~/.cache/msv_planner or $MSV_PLANNER_CACHE) or coarse (seconds).
      estimator_grid: default
      feedback_period: 0.1       # s between feedback messages
      max_concurrent_goals: 2    # further goals are rejected
      default_planner_id: rrt    # goals with an empty planner_id: rrt | rrt_connect

    # SRDF per spatial arm ("model=path"; disable_collisions pairs are not checked). Default: the
    # UR5's shipped msv_planner/systems/data/ur5.srdf.
    # self_collision:
    #   srdf: ["ur5=package://my_robot/config/ur5.srdf"]

    # Names of config/scenes/<name>.yaml, or YAML paths.
    scenes: [narrow_passage, crossroad, random_boxes, arm_tight, arm_cluttered, ur5_boxes]

    # Returned and published trajectories: time-optimal along the path, its corners rounded by
    # collision-checked circular blends (blend_tolerance), at rest only at the ends and at corners
    # whose blend collides. Arms: URDF velocity limits; free bodies: the limits below.
    trajectory:
      time_step: 0.05            # s, largest time between consecutive trajectory points
      blend_tolerance: 0.05      # round corners within this (rad; free bodies m+rad); 0: stop at each
      max_acceleration: [3.0]    # rad/s^2, one value for all joints or one per joint
      default_max_velocity: 1.0  # rad/s, joints without a URDF velocity limit (planar arms)
      max_linear_velocity: 1.0   # m/s, free bodies (speed of the body origin)
      max_angular_velocity: 1.0  # rad/s, free bodies
      max_linear_acceleration: 2.0    # m/s^2
      max_angular_acceleration: 2.0   # rad/s^2
      default_velocity_scaling_factor: 1.0      # goals with max_velocity_scaling_factor = 0
      default_acceleration_scaling_factor: 1.0  # goals with max_acceleration_scaling_factor = 0
    markers:
      snapshots: 8               # body outlines drawn along a plan
      tree: true                 # draw the RRT tree
    threads: 8                   # executor threads
