# Parameters of the msv_planner node (msv_planner/ros/parameters.py documents each one).
# Start: msv_planner_node --ros-args --params-file config/msv_planner.yaml
msv_planner:
  ros__parameters:
    # Built-in names (msv_planner.systems.BUILTIN_SYSTEMS) or URDF paths (package://pkg/... works).
    models: [rod, arrowhead, bracket, polygon64, rod3d, double_pendulum, triple_pendulum]
    default_model: rod
    default_metric: msv          # msv | riemannian
    frame_id: map

    geodesic:
      steps: 20                  # segments M of a discrete geodesic
      max_steps: 200             # largest steps a request may ask for
      perturbations: 2           # MSV solver: perturbed initial guesses per lift
      refine: 2                  # MSV solver: candidates refined through the continuation
      seed: 0

    planner:
      timeout: 10.0              # s, default time limit of a Plan goal
      max_timeout: 300.0         # s, largest time limit a goal may ask for
      max_nodes: 5000            # default tree size limit
      max_nodes_limit: 200000    # largest tree size limit a goal may ask for
      step_size: 0.5             # largest RRT extension
      goal_bias: 0.1             # probability of sampling the goal
      feedback_period: 0.1       # s between feedback messages
      max_concurrent_goals: 2    # further goals are rejected

    # Names of config/scenes/<name>.yaml, or YAML paths.
    scenes: [narrow_passage]

    trajectory:
      time_step: 0.1             # s between waypoints in published trajectories
    markers:
      snapshots: 8               # body outlines drawn along a plan
      tree: true                 # draw the RRT tree
    threads: 8                   # executor threads
