"""Built-in bodies: documented dimensions, registries, and G_B against independent quadrature."""

from __future__ import annotations

import numpy as np
import pytest

from msv_planner import geometry
from msv_planner.geometry import (
    BODIES_2D,
    BODIES_3D,
    Polygon,
    Polyhedron,
    arrowhead,
    bracket,
    regular_polygon,
    rod,
    rod3d,
)
from msv_planner.geometry._reference import (
    polygon_rate_quadrature,
    polyhedron_rate_quadrature,
    sample_twists,
)


def test_package_exports() -> None:
    for name in (
        "Polygon",
        "Polyhedron",
        "rod",
        "arrowhead",
        "bracket",
        "regular_polygon",
        "rod3d",
        "BODIES_2D",
        "BODIES_3D",
    ):
        assert hasattr(geometry, name)


def test_registries_build_fresh_shapes() -> None:
    assert set(BODIES_2D) == {"rod", "arrowhead", "bracket", "regular_polygon"}
    assert set(BODIES_3D) == {"rod3d"}
    for factory in BODIES_2D.values():
        a, b = factory(), factory()
        assert isinstance(a, Polygon) and a is not b
    for factory in BODIES_3D.values():
        assert isinstance(factory(), Polyhedron) and factory() is not factory()


def test_documented_dimensions() -> None:
    r = rod()
    np.testing.assert_allclose(np.ptp(r.vertices, axis=0), [1.0, 0.1])
    np.testing.assert_allclose(r.vertices.mean(axis=0), [0, 0], atol=1e-15)
    a = arrowhead()
    assert a.area == pytest.approx(0.245)
    assert {tuple(p) for p in a.vertices} == {(0.5, 0.0), (-0.5, 0.35), (-0.2, 0.0), (-0.5, -0.35)}
    assert not a.to_shapely().equals(a.to_shapely().convex_hull)  # concave
    b = bracket()
    np.testing.assert_allclose(np.ptp(b.vertices, axis=0), [0.6, 1.0])
    np.testing.assert_allclose(b.vertices.min(axis=0), [-0.3, -0.5])
    assert b.area == pytest.approx(0.2)
    np.testing.assert_allclose(b.centroid, [-0.1, 0.0], atol=1e-12)
    assert b.to_shapely().convex_hull.area > 1.5 * b.area  # concave
    g = regular_polygon()
    assert len(g) == 64
    np.testing.assert_allclose(np.linalg.norm(g.vertices, axis=1), 0.5)
    np.testing.assert_allclose(g.vertices[0], [0.5, 0.0])
    assert len(regular_polygon(6, 2.0)) == 6
    r3 = rod3d()
    np.testing.assert_allclose(np.ptp(r3.vertices, axis=0), [1.0, 0.1, 0.1])
    assert r3.volume == pytest.approx(0.01)


@pytest.mark.parametrize(("n", "radius"), [(2, 1.0), (5.5, 1.0), (6, 0.0), (6, np.nan)])
def test_regular_polygon_rejects_bad_arguments(n: float, radius: float) -> None:
    with pytest.raises(ValueError, match="n >= 3|radius"):
        regular_polygon(n, radius)


@pytest.mark.parametrize("name", sorted(BODIES_2D))
def test_2d_bodies_match_quadrature(name: str) -> None:
    body = BODIES_2D[name]()
    twists = sample_twists(np.random.default_rng(len(name)), 1000, 3, body.vertices)
    np.testing.assert_allclose(
        body.swept_volume_rate(twists),
        polygon_rate_quadrature(body.vertices, twists),
        rtol=1e-9,
        atol=0,
    )


@pytest.mark.parametrize("name", sorted(BODIES_3D))
def test_3d_bodies_match_quadrature(name: str) -> None:
    body = BODIES_3D[name]()
    twists = sample_twists(np.random.default_rng(len(name)), 1000, 6, body.vertices)
    np.testing.assert_allclose(
        body.swept_volume_rate(twists),
        polyhedron_rate_quadrature(body.vertices, body.faces, twists),
        rtol=1e-9,
        atol=0,
    )


def test_rod_physics_2d_and_3d() -> None:
    """1 × 0.1 rod: along its axis W·s, across L·s, rotation about the centre (L²+W²)/4 = 0.2525."""
    r, r3 = rod(), rod3d()
    s = 0.7
    assert r.swept_volume_rate([s, 0, 0]) == pytest.approx(0.1 * s)
    assert r.swept_volume_rate([0, s, 0]) == pytest.approx(1.0 * s)
    assert r.swept_volume_rate([0, 0, s]) == pytest.approx(0.2525 * s)
    assert r3.swept_volume_rate([s, 0, 0, 0, 0, 0]) == pytest.approx(0.1 * 0.1 * s)
    assert r3.swept_volume_rate([0, s, 0, 0, 0, 0]) == pytest.approx(1.0 * 0.1 * s)
    assert r3.swept_volume_rate([0, 0, 0, 0, 0, s]) == pytest.approx(0.1 * 0.2525 * s)
    # rotation about its own axis: only the square cross-section's corners sweep
    assert r3.swept_volume_rate([0, 0, 0, s, 0, 0]) == pytest.approx(1.0 * 0.1**2 / 2 * s)


def test_regular_polygon_rotation_about_centre_is_small_but_positive() -> None:
    g = regular_polygon()
    rate = g.swept_volume_rate([0, 0, 1])
    side = 2 * 0.5 * np.sin(np.pi / 64)
    apothem = 0.5 * np.cos(np.pi / 64)
    expected = 64 * 2 * ((side / 2) ** 2 / 2) / 2  # each edge: ∫|ω t| dt over ±side/2, halved
    assert rate == pytest.approx(expected, rel=1e-12)
    assert 0 < rate < 0.05 * g.swept_volume_rate([apothem, 0, 0])


@pytest.mark.parametrize(
    ("shape", "distinct"),
    [(rod(), 2), (arrowhead(), 4), (bracket(), 6), (rod3d(), 6), (regular_polygon(6, 0.5), 3)],
)
def test_equivalent_simplices_give_the_same_derivatives(shape, distinct: int) -> None:
    """The derivatives taken once per class of equivalent simplices (opposite edges and faces)
    equal CasADi's derivatives of the whole smoothed sum, simplex by simplex."""
    import casadi as ca

    operator = shape._operator
    assert len(operator.classes) == distinct
    assert sum(count for _, count in operator.classes) == operator.m
    xi, eps = ca.SX.sym("xi", operator.dof), 1e-3
    whole = shape.swept_volume_rate_symbolic(xi, eps)
    hessian, gradient = ca.hessian(whole, xi)
    reference = ca.Function("reference", [xi], [whole, gradient, hessian])
    grouped = ca.Function(
        "grouped", [xi], list(shape.swept_volume_rate_derivatives_symbolic(xi, eps))
    )
    for twist in sample_twists(np.random.default_rng(3), 8, operator.dof, shape.vertices):
        for want, got in zip(reference(twist), grouped(twist)):
            np.testing.assert_allclose(np.array(got), np.array(want), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("scale", [1.0, 1e-6, 1e4])
def test_equivalent_simplices_do_not_depend_on_the_body_size(scale: float) -> None:
    """A generic non-convex hexagon has no two equivalent edges at any size (an absolute rounding
    merged two of them at 1e-6 m, 5 % off its G), and a rod of any size has two classes."""
    import casadi as ca

    hexagon = Polygon(
        scale * np.array([[0, 0], [1, 0], [1.3, 0.6], [0.7, 0.4], [0.5, 1.1], [-0.2, 0.7]])
    )
    assert len(hexagon._operator.classes) == 6
    assert len(Polygon(scale * rod().vertices)._operator.classes) == 2
    xi = ca.SX.sym("xi", 3)
    eps = 1e-3 * scale
    grouped = ca.Function("g", [xi], [hexagon.swept_volume_rate_derivatives_symbolic(xi, eps)[0]])
    whole = ca.Function("w", [xi], [hexagon.swept_volume_rate_symbolic(xi, eps)])
    twist = np.array([0.3 * scale, -0.2 * scale, 0.7])
    assert float(grouped(twist)) == pytest.approx(float(whole(twist)), rel=1e-12)
