"""Planning layer: motion spaces over a metric, RRT / RRT-Connect, collision checking, scenes.

The planner (:class:`RRT`) never knows which metric it uses: it works on a :class:`MotionSpace`
(sampling, distance estimates, steering along the metric's geodesics, nearest neighbours) and a
validity checker (:func:`make_checker`). Scenes are YAML files under ``config/scenes``.
"""

from msv_planner.planning.collision import (
    Box,
    Box3D,
    CoalChecker,
    CollisionChecker,
    PolygonChecker,
    make_checker,
)
from msv_planner.planning.estimators import (
    ChartDistance,
    LineSweepEstimator,
    TableEstimator,
    TableGrid,
    make_estimator,
)
from msv_planner.planning.rrt import RRT, PlanReport, PlanStatus, Tree
from msv_planner.planning.scenes import PlannerSettings, Scene, load_scene, scene_names
from msv_planner.planning.space import (
    PLANNING_METRIC_OPTIONS,
    Edge,
    MotionSpace,
    NearestNeighbors,
    planning_metric,
)

__all__ = [
    "PLANNING_METRIC_OPTIONS",
    "RRT",
    "Box",
    "Box3D",
    "ChartDistance",
    "CoalChecker",
    "CollisionChecker",
    "Edge",
    "LineSweepEstimator",
    "MotionSpace",
    "NearestNeighbors",
    "PlanReport",
    "PlanStatus",
    "PlannerSettings",
    "PolygonChecker",
    "Scene",
    "TableEstimator",
    "TableGrid",
    "Tree",
    "load_scene",
    "make_checker",
    "make_estimator",
    "planning_metric",
    "scene_names",
]
