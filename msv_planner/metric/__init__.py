"""Metric layer: minimum swept-volume geodesics and d', and the canonical Riemannian baseline."""

from msv_planner.metric.action import (
    GeodesicResult,
    path_swept_volume,
    step_swept_volumes,
    step_twists,
)
from msv_planner.metric.api import distance, distances, geodesic, geodesics, make_metric
from msv_planner.metric.base import Metric, metric_names
from msv_planner.metric.riemannian import RiemannianMetric
from msv_planner.metric.swept_volume import SweptVolumeMetric

__all__ = [
    "GeodesicResult",
    "Metric",
    "RiemannianMetric",
    "SweptVolumeMetric",
    "distance",
    "distances",
    "geodesic",
    "geodesics",
    "make_metric",
    "metric_names",
    "path_swept_volume",
    "step_swept_volumes",
    "step_twists",
]
