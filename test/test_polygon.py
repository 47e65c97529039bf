"""Polygon: validation, exact G_B against independent quadratures, norm and physics properties."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely import affinity

from msv_planner.geometry import Polygon, arrowhead, bracket, rod
from msv_planner.geometry._kernels import segment_mean_exact, segment_mean_smooth
from msv_planner.geometry._reference import (
    polygon_rate_adaptive,
    polygon_rate_quadrature,
    sample_twists,
)

RTOL = 1e-9


def star_polygon(rng: np.random.Generator, n: int) -> Polygon:
    """Random star-shaped (generally concave) polygon: increasing angles, random radii."""
    theta = np.sort(rng.uniform(0, 2 * np.pi, n))
    theta = np.unique(np.round(theta, 6))
    r = rng.uniform(0.2, 1.0, len(theta))
    c = rng.uniform(-0.5, 0.5, 2)
    return Polygon(c + r[:, None] * np.stack([np.cos(theta), np.sin(theta)], axis=1))


@pytest.fixture(scope="module")
def stars() -> list[Polygon]:
    rng = np.random.default_rng(7)
    polys = [star_polygon(rng, n) for n in (5, 8, 13, 40)]
    assert any(not p.to_shapely().equals(p.to_shapely().convex_hull) for p in polys)  # concave
    return polys


# --------------------------------------------------------------------------- construction
def test_orientation_is_normalised_to_ccw() -> None:
    cw = [(0, 0), (0, 1), (2, 1), (2, 0)]
    p = Polygon(cw)
    assert p.area == pytest.approx(2.0)
    assert shapely.LinearRing(p.vertices).is_ccw
    np.testing.assert_array_equal(p.vertices, np.array(cw[::-1], dtype=float))
    assert p.vertices.dtype == np.float64 and p.vertices.shape == (4, 2)
    with pytest.raises(ValueError):
        p.vertices[0, 0] = 5.0  # read-only
    np.testing.assert_allclose(
        Polygon(cw).swept_volume_rate([0.3, -1, 2]),
        Polygon(cw[::-1]).swept_volume_rate([0.3, -1, 2]),
        rtol=1e-14,
    )


def test_properties() -> None:
    p = rod()
    assert p.area == pytest.approx(0.1)
    assert p.perimeter == pytest.approx(2.2)
    np.testing.assert_allclose(p.centroid, [0, 0], atol=1e-15)
    np.testing.assert_allclose(p.edge_normals[0], [0, -1])
    assert p.edges.shape == (4, 2, 2)
    assert p.to_shapely().area == pytest.approx(p.area)
    assert len(p) == 4 and "Polygon" in repr(p)


@pytest.mark.parametrize(
    ("vertices", "match"),
    [
        ([(0, 0), (1, 0)], "at least 3"),
        ([0, 1, 2], "shape"),
        ([(0, 0, 0), (1, 0, 0), (0, 1, 0)], "shape"),
        ([(0, 0), (1, np.nan), (0, 1)], "NaN"),
        ([(0, 0), (1, np.inf), (0, 1)], "NaN or inf"),
        ([(0, 0), (1, 0), (2, 0)], "degenerate"),
        ([(0, 0), (1, 0), (0.5, 1e-14)], "degenerate"),
        ([(0, 0), (1, 0), (1, 0), (0, 1)], "repeated"),
        ([(0, 0), (1, 0), (0, 1), (0, 0)], "repeated"),
        ([(0, 0), (2, 2), (2, 0), (0, 1)], "self-intersecting"),
        ([(0, 0), (2, 0), (2, 2), (1, -1), (0, 2)], "self-intersecting"),
        ([("a", 0), (1, 0), (0, 1)], "numeric"),
    ],
)
def test_bad_polygons_raise(vertices: list, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        Polygon(vertices)


@pytest.mark.parametrize(
    ("twist", "match"),
    [
        ([1.0, 2.0], "wrong twist shape"),
        (np.zeros((4, 6)), "wrong twist shape"),
        (3.0, "wrong twist shape"),
        ([1.0, np.nan, 0.0], "NaN"),
        ([[1.0, 0.0, np.inf]], "NaN or inf"),
        (["x", 0, 0], "numeric"),
    ],
)
def test_bad_twists_raise(twist: object, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        rod().swept_volume_rate(twist)


# --------------------------------------------------------------------------- exactness
def test_matches_gauss_quadrature_on_random_concave_polygons(stars: list[Polygon]) -> None:
    rng = np.random.default_rng(11)
    for poly in stars:
        twists = sample_twists(rng, 1000, 3, poly.vertices)
        exact = poly.swept_volume_rate(twists)
        quad = polygon_rate_quadrature(poly.vertices, twists)
        np.testing.assert_allclose(exact, quad, rtol=RTOL, atol=0)


def test_matches_adaptive_quadpack(stars: list[Polygon]) -> None:
    rng = np.random.default_rng(12)
    poly = stars[1]
    for twist in sample_twists(rng, 12, 3, poly.vertices):
        assert poly.swept_volume_rate(twist) == pytest.approx(
            polygon_rate_adaptive(poly.vertices, twist), rel=1e-10
        )


def test_quadrature_detects_a_wrong_closed_form(stars: list[Polygon]) -> None:
    """The reference is sharp: the unsplit trapezoid (|f0| + |f1|)/2 is rejected."""
    rng = np.random.default_rng(13)
    poly = stars[2]
    twists = sample_twists(rng, 200, 3, poly.vertices)
    v0, v1 = poly.vertices, np.roll(poly.vertices, -1, axis=0)
    d = v1 - v0
    n = np.stack([d[:, 1], -d[:, 0]], axis=1)
    f0 = twists[:, :2] @ n.T + twists[:, 2:] * (v0[:, 0] * n[:, 1] - v0[:, 1] * n[:, 0])
    f1 = twists[:, :2] @ n.T + twists[:, 2:] * (v1[:, 0] * n[:, 1] - v1[:, 1] * n[:, 0])
    wrong = 0.25 * np.sum(np.abs(f0) + np.abs(f1), axis=1)
    quad = polygon_rate_quadrature(poly.vertices, twists)
    assert np.max(np.abs(wrong - quad) / quad) > 1e-2


def test_batch_shapes_and_scalar() -> None:
    p = arrowhead()
    rng = np.random.default_rng(3)
    t = rng.normal(size=(4, 5, 3))
    g = p.swept_volume_rate(t)
    assert g.shape == (4, 5)
    assert isinstance(p.swept_volume_rate(t[0, 0]), float)
    assert p.swept_volume_rate(t[0, 0]) == g[0, 0]
    assert p.swept_volume_rate(np.zeros((0, 3))).shape == (0,)
    np.testing.assert_array_equal(p.swept_volume_rate(t.reshape(-1, 3)), g.ravel())


def test_tiny_and_huge_twists_are_homogeneous() -> None:
    p = bracket()
    t = np.array([0.3, -0.2, 1.1])
    g = p.swept_volume_rate(t)
    for s in (1e-300, 1e-150, 1e150, 1e300):
        assert p.swept_volume_rate(s * t) == pytest.approx(s * g, rel=1e-14)


# --------------------------------------------------------------------------- norm properties
finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False, allow_subnormal=False)
twist3 = st.tuples(finite, finite, finite).map(np.array)
BODIES = [rod(), arrowhead(), bracket()]


@settings(max_examples=150, deadline=None)
@given(xi=twist3, eta=twist3, lam=st.floats(-1e3, 1e3), k=st.integers(0, len(BODIES) - 1))
def test_norm_properties(xi: np.ndarray, eta: np.ndarray, lam: float, k: int) -> None:
    body = BODIES[k]
    g_xi, g_eta = body.swept_volume_rate(xi), body.swept_volume_rate(eta)
    scale = 1e-12 * (g_xi + g_eta)
    assert body.swept_volume_rate(lam * xi) == pytest.approx(abs(lam) * g_xi, rel=1e-12, abs=1e-300)
    assert body.swept_volume_rate(xi + eta) <= g_xi + g_eta + scale
    if np.any(xi != 0):
        assert g_xi > 0
    else:
        assert g_xi == 0


def test_zero_twist_is_zero() -> None:
    assert arrowhead().swept_volume_rate([0.0, 0.0, 0.0]) == 0.0
    assert np.all(arrowhead().swept_volume_rate(np.zeros((3, 3))) == 0.0)


# --------------------------------------------------------------------------- physics
@pytest.mark.parametrize(("length", "width"), [(1.0, 0.1), (2.0, 0.5)])
def test_rod_translation_and_rotation(length: float, width: float) -> None:
    p = rod(length, width)
    for s in (0.5, -2.0):
        assert p.swept_volume_rate([s, 0, 0]) == pytest.approx(width * abs(s), rel=1e-14)
        assert p.swept_volume_rate([0, s, 0]) == pytest.approx(length * abs(s), rel=1e-14)
        rot = (length**2 + width**2) / 4 * abs(s)
        assert p.swept_volume_rate([0, 0, s]) == pytest.approx(rot, rel=1e-14)
    assert rod().swept_volume_rate([0, 0, 1]) == pytest.approx(0.2525, rel=1e-14)


@pytest.mark.parametrize("body", [arrowhead(), bracket(), rod()], ids=repr)
def test_half_abs_equals_positive_part(body: Polygon) -> None:
    """½∮|f| = ∮max(0, f) because ∮ f = 0 for rigid motions (zero divergence)."""
    twists = sample_twists(np.random.default_rng(5), 300, 3, body.vertices)
    g = body.swept_volume_rate(twists)
    pos = polygon_rate_quadrature(body.vertices, twists, part="positive")
    signed = polygon_rate_quadrature(body.vertices, twists, part="signed")
    np.testing.assert_allclose(pos, g, rtol=1e-12)
    assert np.all(np.abs(signed) <= 1e-12 * g)


def _newly_swept_area(poly: shapely.Polygon, twist: np.ndarray, t: float) -> float:
    """area(B_t \\ B_0) for the exact SE(2) exponential of the body twist over time t."""
    vx, vy, w = twist * t
    if abs(w) < 1e-14:
        px, py = vx, vy
    else:
        a, b = np.sin(w) / w, (1 - np.cos(w)) / w
        px, py = a * vx - b * vy, b * vx + a * vy
    moved = affinity.affine_transform(poly, [np.cos(w), -np.sin(w), np.sin(w), np.cos(w), px, py])
    return moved.difference(poly).area


@pytest.mark.parametrize("body", [arrowhead(), bracket()], ids=repr)
def test_finite_difference_of_swept_area_with_shapely(body: Polygon) -> None:
    """area(B_t \\ B_0)/t -> G on concave bodies (Richardson-extrapolated, t = 1e-3)."""
    rng = np.random.default_rng(9)
    shape = body.to_shapely()
    for twist in rng.normal(size=(10, 3)):
        t = 1e-3
        d1 = _newly_swept_area(shape, twist, t) / t
        d2 = _newly_swept_area(shape, twist, t / 2) / (t / 2)
        assert 2 * d2 - d1 == pytest.approx(body.swept_volume_rate(twist), rel=1e-4)


# --------------------------------------------------------------------------- symbolic
@pytest.mark.parametrize("kind", [ca.SX, ca.MX])
def test_symbolic_converges_and_is_smooth(kind: type, stars: list[Polygon]) -> None:
    rng = np.random.default_rng(21)
    x = kind.sym("xi", 3)
    for body in [arrowhead(), stars[3]]:
        expr = body.swept_volume_rate_symbolic(x, 1e-6)
        fun = ca.Function("g", [x], [expr, ca.jacobian(expr, x), ca.hessian(expr, x)[0]])
        for twist in sample_twists(rng, 50, 3, body.vertices):
            val, jac, hess = (np.asarray(v) for v in fun(twist))
            exact = body.swept_volume_rate(twist)
            assert abs(val.item() - exact) <= 1e-4 * exact
            assert np.all(np.isfinite(jac)) and np.all(np.isfinite(hess))


def test_symbolic_error_shrinks_with_smoothing() -> None:
    body = bracket()
    twists = sample_twists(np.random.default_rng(22), 40, 3, body.vertices)
    exact = body.swept_volume_rate(twists)
    x = ca.SX.sym("xi", 3)
    errs = []
    for eps in (1e-2, 1e-4, 1e-6):
        fun = ca.Function("g", [x], [body.swept_volume_rate_symbolic(x, eps)])
        smooth = np.array([float(fun(t)) for t in twists])
        errs.append(np.max(np.abs(smooth - exact) / exact))
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 1e-4


def test_symbolic_gradient_matches_numeric_away_from_kinks() -> None:
    body = arrowhead()
    x = ca.SX.sym("xi", 3)
    expr = body.swept_volume_rate_symbolic(x, 1e-9)
    grad = ca.Function("dg", [x], [ca.gradient(expr, x)])
    twist = np.array([0.37, -0.81, 0.55])
    h = 1e-6
    fd = [
        (body.swept_volume_rate(twist + h * e) - body.swept_volume_rate(twist - h * e)) / (2 * h)
        for e in np.eye(3)
    ]
    np.testing.assert_allclose(np.asarray(grad(twist)).ravel(), fd, rtol=1e-6, atol=1e-9)


def test_smoothed_segment_mean_is_an_upper_bound_within_eps() -> None:
    rng = np.random.default_rng(4)
    f0, f1 = rng.normal(size=(2, 100000)) * 10.0 ** rng.uniform(-4, 1, size=(2, 100000))
    eps = 1e-3
    exact = segment_mean_exact(f0, f1)
    smooth = segment_mean_smooth(f0, f1, eps)
    assert np.all(smooth >= exact - 1e-15) and np.all(smooth - exact <= eps)


def test_symbolic_input_validation() -> None:
    body = rod()
    with pytest.raises(ValueError, match="wrong twist shape"):
        body.swept_volume_rate_symbolic(ca.SX.sym("x", 4), 1e-3)
    with pytest.raises(ValueError, match="smoothing"):
        body.swept_volume_rate_symbolic(ca.SX.sym("x", 3), 0.0)
    with pytest.raises(ValueError, match="smoothing"):
        body.swept_volume_rate_symbolic(ca.SX.sym("x", 3), float("nan"))
    row = body.swept_volume_rate_symbolic(ca.DM([[0.0, 1.0, 0.0]]), 1e-9)
    assert float(row) == pytest.approx(1.0, rel=1e-8)
    eps = ca.SX.sym("eps")
    x = ca.SX.sym("x", 3)
    fun = ca.Function("g", [x, eps], [body.swept_volume_rate_symbolic(x, eps)])
    assert float(fun([1, 0, 0], 1e-9)) == pytest.approx(0.1, rel=1e-8)
