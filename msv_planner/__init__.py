"""msv_planner: motion planning with the minimum swept-volume metric."""
