"""Planning layer: motion spaces over a metric, RRT / RRT-Connect / RRT* / lazy PRM, collision
checking, scenes.

The planners (:class:`RRT`, :class:`RRTStar`, :class:`PRM`, each a :class:`Planner` answering a
:class:`PlanQuery`) never know which metric they use: they
work on a :class:`MotionSpace` (sampling, distance estimates, steering along the metric's
geodesics, nearest neighbours), a validity checker (:func:`make_checker`) and a
:class:`MotionValidator` (edge checks and near-miss repair); a :class:`PathSimplifier` shortens
what they find, called by the caller (:class:`SimplifiedPlanner`). Scenes are YAML files under ``config/scenes``. The names below are the
public ones; the modules hold the rest (estimators, tables, charts).
"""

from msv_planner.planning.collision import Box, Box3D, CollisionChecker, make_checker
from msv_planner.planning.estimators import TableGrid, make_estimator
from msv_planner.planning.obstacles import Cylinder3D, Disc, Sphere3D
from msv_planner.planning.prm import PRM
from msv_planner.planning.query import Planner, PlanQuery
from msv_planner.planning.rrt import RRT, PlanReport, PlanStatus
from msv_planner.planning.rrt_star import RRTStar
from msv_planner.planning.scenes import ALGORITHMS, PlannerSettings, Scene, load_scene, scene_names
from msv_planner.planning.simplify import PathSimplifier, SimplifiedPlanner
from msv_planner.planning.space import PLANNING_METRIC_OPTIONS, Edge, MotionSpace, planning_metric
from msv_planner.planning.validator import MotionValidator

# CollisionChecker and PlannerSettings: still imported from here by ros/planning_job.py
__all__ = [
    "ALGORITHMS",
    "PLANNING_METRIC_OPTIONS",
    "PRM",
    "RRT",
    "Box",
    "Box3D",
    "CollisionChecker",
    "Cylinder3D",
    "Disc",
    "Edge",
    "MotionSpace",
    "MotionValidator",
    "PathSimplifier",
    "PlanQuery",
    "PlanReport",
    "PlanStatus",
    "Planner",
    "PlannerSettings",
    "RRTStar",
    "Scene",
    "SimplifiedPlanner",
    "Sphere3D",
    "TableGrid",
    "load_scene",
    "make_checker",
    "make_estimator",
    "planning_metric",
    "scene_names",
]
