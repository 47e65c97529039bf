"""Planning layer: motion spaces over a metric, RRT / RRT-Connect, collision checking, scenes.

The planner (:class:`RRT`) never knows which metric it uses: it works on a :class:`MotionSpace`
(sampling, distance estimates, steering along the metric's geodesics, nearest neighbours) and a
validity checker (:func:`make_checker`). Scenes are YAML files under ``config/scenes``.
"""

from msv_planner.metric import make_metric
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
    PreselectEstimator,
    TableEstimator,
    TableGrid,
    make_estimator,
)
from msv_planner.planning.rrt import RRT, PlanReport, PlanStatus, Tree
from msv_planner.planning.scenes import PlannerSettings, Scene, load_scene, scene_names
from msv_planner.planning.space import Edge, MotionSpace, NearestNeighbors
from msv_planner.systems import KinematicSystem

#: Metric options used for planning. One initial guess per lift and one refined candidate: on the
#: arrowhead and the two-link arm this gave the same d' as the default (3 guesses, 2 refined) on
#: every sampled pair, at a third of the cost.
PLANNING_METRIC_OPTIONS = {"msv": {"steps": 12, "perturbations": 0, "refine": 1}, "riemannian": {}}


def planning_metric(system: KinematicSystem, name: str):
    """The metric ``name`` ("msv" or "riemannian") of ``system`` with the planning options."""
    if name not in PLANNING_METRIC_OPTIONS:
        raise ValueError(
            f"unknown metric {name!r}: expected one of {sorted(PLANNING_METRIC_OPTIONS)}"
        )
    return make_metric(system, name, **PLANNING_METRIC_OPTIONS[name])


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
    "PreselectEstimator",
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
