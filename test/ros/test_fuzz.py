"""Hypothesis: >= 500 malformed requests each get the right refusal; the node still answers well."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from msv_planner.metric import make_metric
from msv_planner.systems import load_system
from msv_planner_msgs.msg import ErrorCodes

MODELS = {"rod": 3, "arrowhead": 3, "double_pendulum": 2, "triple_pendulum": 3, "rod3d": 7}
EXAMPLES = 500
NAMES = st.text(
    alphabet=st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"),
    min_size=1,
    max_size=24,
)
FINITE = st.floats(min_value=-1e3, max_value=1e3, allow_nan=False, allow_infinity=False)
NON_FINITE = st.sampled_from([math.nan, math.inf, -math.inf])


def valid_configuration(draw, model: str) -> list[float]:
    if model == "rod3d":
        position = draw(st.lists(FINITE, min_size=3, max_size=3))
        angle = draw(st.floats(-math.pi, math.pi))
        return [*position, 0.0, 0.0, math.sin(angle / 2), math.cos(angle / 2)]
    return draw(st.lists(FINITE, min_size=MODELS[model], max_size=MODELS[model]))


@st.composite
def bad_requests(draw):
    """(service, request fields, expected code) with exactly one defect."""
    service = draw(st.sampled_from(["distance", "geodesic"]))
    model = draw(st.sampled_from(sorted(MODELS)))
    metric = draw(st.sampled_from(["", "msv", "riemannian"]))
    fields = {
        "model": model,
        "metric": metric,
        "start": valid_configuration(draw, model),
        "goal": valid_configuration(draw, model),
    }
    defects = ["model", "metric", "start_length", "start_value", "goal_length", "goal_value"]
    if service == "geodesic":
        defects.append("steps")
    if model == "rod3d":
        defects.append("quaternion")
    defect = draw(st.sampled_from(defects))
    nq = MODELS[model]
    code = None
    if defect == "model":
        fields["model"] = draw(NAMES.filter(lambda s: s not in MODELS and s not in _LOADED))
        code = ErrorCodes.INVALID_GROUP_NAME
    elif defect == "metric":
        fields["metric"] = draw(NAMES.filter(lambda s: s not in ("msv", "riemannian")))
        code = ErrorCodes.INVALID_METRIC
    elif defect.endswith("_length"):
        size = draw(st.integers(0, 12).filter(lambda n: n != nq))
        fields[defect.split("_")[0]] = draw(st.lists(FINITE, min_size=size, max_size=size))
    elif defect.endswith("_value"):
        which = defect.split("_")[0]
        index = draw(st.integers(0, nq - 1))
        fields[which][index] = draw(NON_FINITE)
    elif defect == "steps":
        fields["steps"] = draw(st.one_of(st.just(1), st.integers(201, 2**32 - 1)))
        code = ErrorCodes.INVALID_PLANNER_LIMITS
    elif defect == "quaternion":
        scale = draw(st.floats(0.0, 10.0).filter(lambda s: abs(s - 1.0) > 1e-3))
        fields["start"][3:] = [scale * v for v in fields["start"][3:]]
        code = ErrorCodes.INVALID_ROBOT_STATE
    if code is None:
        code = (
            ErrorCodes.INVALID_ROBOT_STATE
            if defect.startswith("start")
            else ErrorCodes.INVALID_GOAL_CONSTRAINTS
        )
    return service, fields, code


_LOADED = {"bracket", "polygon64", "ur5"}
_SEEN = {"count": 0}


@settings(
    max_examples=EXAMPLES,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
@given(bad_requests())
def test_malformed_requests_are_refused(client, case):
    service, fields, code = case
    call = client.compute_distance if service == "distance" else client.compute_geodesic
    response = call(timeout=30.0, **fields)
    assert not response.success, fields
    assert response.error_code == code, (fields, response.message)
    assert response.message
    _SEEN["count"] += 1


def test_still_correct_after_the_fuzzing(client):
    assert _SEEN["count"] >= EXAMPLES
    start, goal = np.array([0.0, 0.0, 0.0]), np.array([0.7, -0.2, 0.9])
    response = client.compute_distance(model="rod", start=start.tolist(), goal=goal.tolist())
    assert response.success, response.message
    core = make_metric(load_system("rod"), "msv", steps=20, seed=0)
    assert response.distance == pytest.approx(core.dist(start, goal), rel=1e-9)
