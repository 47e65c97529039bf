"""Polyhedron: validation, constructors, exact G_B against quadrature, the paper's appendix formula."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from msv_planner.geometry import Polygon, Polyhedron, appendix_facet_rates, arrowhead, bracket
from msv_planner.geometry._kernels import triangle_mean_exact
from msv_planner.geometry._reference import polyhedron_rate_quadrature, sample_twists

RTOL = 1e-9
L_SHAPE = Polygon([(0, 0), (1, 0), (1, 0.3), (0.3, 0.3), (0.3, 0.8), (0, 0.8)])


def star_polyhedron(rng: np.random.Generator, n: int = 40) -> Polyhedron:
    """Non-convex star-shaped polyhedron: hull of sphere points, then radii randomised (triangles)."""
    p = rng.normal(size=(n, 3))
    p /= np.linalg.norm(p, axis=1)[:, None]
    hull = Polyhedron.convex_hull(p)
    r = rng.uniform(0.5, 1.0, size=len(hull.vertices))
    return Polyhedron(hull.vertices * r[:, None], hull.faces)


def dented_cube() -> Polyhedron:
    """Unit cube whose top face is a concave pyramid pushed inwards (a non-convex, non-prism body)."""
    cube = Polyhedron.box(1.0)
    v = np.vstack([cube.vertices, [[0.0, 0.0, 0.1]]])
    top = next(f for f in cube.faces if np.all(v[list(f), 2] > 0.4))
    faces = [f for f in cube.faces if f != top]
    faces += [(top[i], top[(i + 1) % 4], 8) for i in range(4)]
    return Polyhedron(v, faces)


@pytest.fixture(scope="module")
def nonconvex() -> dict[str, Polyhedron]:
    return {
        "extruded arrowhead": Polyhedron.extrude(arrowhead(), 0.2),
        "L-block": Polyhedron.extrude(L_SHAPE, 0.5),
        "extruded bracket": Polyhedron.extrude(bracket(), 0.3),
        "star": star_polyhedron(np.random.default_rng(3)),
        "dented cube": dented_cube(),
    }


# --------------------------------------------------------------------------- construction
def test_box_and_constructors() -> None:
    b = Polyhedron.box((1.0, 2.0, 3.0), center=(1, -1, 2))
    assert b.volume == pytest.approx(6.0)
    assert b.area == pytest.approx(22.0)
    np.testing.assert_allclose(b.vertices.mean(axis=0), [1, -1, 2])
    assert len(b.faces) == 6 and all(len(f) == 4 for f in b.faces)
    hull = Polyhedron.convex_hull(np.random.default_rng(0).uniform(-1, 1, (50, 3)))
    assert hull.volume > 0
    cube_hull = Polyhedron.convex_hull(np.vstack([b.vertices, b.vertices.mean(axis=0)]))
    assert len(cube_hull.faces) == 6 and all(len(f) == 4 for f in cube_hull.faces)
    assert cube_hull.volume == pytest.approx(6.0)
    prism = Polyhedron.extrude(L_SHAPE, 0.5)
    assert prism.volume == pytest.approx(L_SHAPE.area * 0.5)
    assert prism.area == pytest.approx(2 * L_SHAPE.area + 0.5 * L_SHAPE.perimeter)
    assert "Polyhedron" in repr(prism)
    with pytest.raises(ValueError):
        b.vertices[0, 0] = 1.0


def test_faces_are_outward_and_reversed_input_is_flipped() -> None:
    b = Polyhedron.box(1.0)
    flipped = Polyhedron(b.vertices, [f[::-1] for f in b.faces])
    assert flipped.volume == pytest.approx(1.0)
    assert flipped.faces == b.faces
    centres = np.array([b.vertices[list(f)].mean(axis=0) for f in b.faces])
    assert np.all(np.einsum("ij,ij->i", b.face_normals, centres) > 0)


def _box_mesh() -> tuple[np.ndarray, list[tuple[int, ...]]]:
    b = Polyhedron.box(1.0)
    return b.vertices.copy(), list(b.faces)


def _bad_meshes() -> list[tuple[np.ndarray, list, str]]:
    v, f = _box_mesh()
    cases = [
        (v, f[:-1], "open mesh: edge"),
        (v, [f[0][::-1]] + f[1:], "inconsistent face orientation"),
        (v, f + [f[0]], "non-manifold"),
        (v, [f[0][:2]] + f[1:], "fewer than 3"),
        (v, [(f[0][0], f[0][1], f[0][1], f[0][2])] + f[1:], "repeats a vertex"),
        (v, [(0, 1, 99)] + f[1:], "out of range"),
        (v, [(0, 1.5, 2)] + f[1:], "non-integer"),
        (v, f[:3], "at least 4 faces"),
        (v[:, :2], f, "shape"),
        (v[:3], f, "at least 4 vertices"),
        (np.where(np.arange(8)[:, None] == 0, np.nan, v), f, "NaN"),
        (v * np.array([1.0, 1.0, 0.0]), f, "degenerate"),
    ]
    bent = v.copy()
    bent[f[0][0]] += 0.01 * Polyhedron.box(1.0).face_normals[0]
    cases.append((bent, f, "non-planar face 0"))
    prism = Polyhedron.extrude(L_SHAPE, 0.5)
    cap = prism.faces[1]
    crossed = (cap[0], cap[2], cap[1]) + cap[3:]
    pf = list(prism.faces)
    cases.append((prism.vertices, pf[:1] + [crossed] + pf[2:], "self-intersecting face 1"))
    two = np.vstack([v, v + 5.0])
    cases.append((two, f + [tuple(i + 8 for i in fc[::-1]) for fc in f], "degenerate|volume"))
    return cases


@pytest.mark.parametrize(("vertices", "faces", "match"), _bad_meshes())
def test_bad_meshes_raise(vertices: np.ndarray, faces: list, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        Polyhedron(vertices, faces)


def test_bad_constructor_arguments_raise() -> None:
    with pytest.raises(ValueError, match="size"):
        Polyhedron.box((1.0, 0.0, 1.0))
    with pytest.raises(ValueError, match="height"):
        Polyhedron.extrude(arrowhead(), -1.0)
    with pytest.raises(ValueError, match="degenerate point set"):
        Polyhedron.convex_hull(np.random.default_rng(0).normal(size=(10, 2)) @ np.ones((2, 3)))


@pytest.mark.parametrize(
    ("twist", "match"),
    [([1.0, 2.0, 3.0], "wrong twist shape"), ([0, 0, 0, 0, np.nan, 0], "NaN")],
)
def test_bad_twists_raise(twist: object, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        Polyhedron.box(1.0).swept_volume_rate(twist)


# --------------------------------------------------------------------------- exactness
def test_triangle_kernel_against_brute_force() -> None:
    """Split formula vs a fine midpoint rule on the reference triangle, zero vertices included."""
    n = 600  # n² congruent sub-triangles, centroid rule on each
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    up, down = i + j <= n - 1, i + j <= n - 2
    b1 = np.concatenate([(i[up] + 1 / 3) / n, (i[down] + 2 / 3) / n])
    b2 = np.concatenate([(j[up] + 1 / 3) / n, (j[down] + 2 / 3) / n])
    assert b1.size == n * n
    rng = np.random.default_rng(1)
    values = list(rng.normal(size=(6, 3))) + [np.array([-1.0, 0.0, 2.0]), np.array([0.0, 0, 3])]
    for f in values:
        brute = np.mean(np.abs(f[0] * (1 - b1 - b2) + f[1] * b1 + f[2] * b2))
        assert triangle_mean_exact(*f) == pytest.approx(brute, rel=2e-5)


def test_matches_quadrature_on_nonconvex_polyhedra(nonconvex: dict[str, Polyhedron]) -> None:
    rng = np.random.default_rng(17)
    for name, body in nonconvex.items():
        twists = sample_twists(rng, 1000, 6, body.vertices)
        exact = body.swept_volume_rate(twists)
        quad = polyhedron_rate_quadrature(body.vertices, body.faces, twists)
        np.testing.assert_allclose(exact, quad, rtol=RTOL, atol=0, err_msg=name)


def test_stable_near_parallel_rotation() -> None:
    """ω almost along a (rotated) face normal: the stable formula keeps 1e-9 agreement."""
    rot = Rotation.from_rotvec([0.3, -0.5, 0.7]).as_matrix()
    cube = Polyhedron.box(1.0, center=(0.4, -0.3, 0.2))
    body = Polyhedron(cube.vertices @ rot.T, cube.faces)
    axis, perp = rot[:, 2], rot[:, 0]
    rng = np.random.default_rng(5)
    for t in (1e-4, 1e-7, 1e-10, 0.0):
        w = np.sqrt(1 - t * t) * axis + t * perp
        twists = np.hstack([rng.normal(size=(200, 3)), rng.uniform(0.1, 3, (200, 1)) * w])
        exact = body.swept_volume_rate(twists)
        quad = polyhedron_rate_quadrature(body.vertices, body.faces, twists)
        np.testing.assert_allclose(exact, quad, rtol=RTOL, atol=0)


def test_planar_motion_of_prisms_is_height_times_footprint_rate() -> None:
    rng = np.random.default_rng(2)
    for poly, h in [
        (Polygon([(-0.5, -0.1), (0.5, -0.1), (0.5, 0.1), (-0.5, 0.1)]), 0.3),
        (arrowhead(), 0.2),
        (L_SHAPE, 0.7),
    ]:
        prism = Polyhedron.extrude(poly, h)
        planar = rng.normal(size=(300, 3))
        full = np.zeros((300, 6))
        full[:, [0, 1, 5]] = planar
        np.testing.assert_allclose(
            prism.swept_volume_rate(full), h * poly.swept_volume_rate(planar), rtol=1e-12
        )
    box = Polyhedron.box((1.0, 0.2, 0.3))
    foot = Polygon([(-0.5, -0.1), (0.5, -0.1), (0.5, 0.1), (-0.5, 0.1)])
    full = np.zeros((300, 6))
    full[:, [0, 1, 5]] = planar
    np.testing.assert_allclose(box.swept_volume_rate(full), 0.3 * foot.swept_volume_rate(planar))


def test_norm_properties_3d(nonconvex: dict[str, Polyhedron]) -> None:
    rng = np.random.default_rng(8)
    body = nonconvex["star"]
    xi, eta = sample_twists(rng, 500, 6, body.vertices), sample_twists(rng, 500, 6, body.vertices)
    lam = rng.normal(size=500) * 10.0 ** rng.uniform(-3, 3, 500)
    g_xi, g_eta = body.swept_volume_rate(xi), body.swept_volume_rate(eta)
    np.testing.assert_allclose(
        body.swept_volume_rate(lam[:, None] * xi), np.abs(lam) * g_xi, rtol=1e-12
    )
    assert np.all(body.swept_volume_rate(xi + eta) <= (g_xi + g_eta) * (1 + 1e-12))
    assert np.all(g_xi > 0)
    assert body.swept_volume_rate(np.zeros(6)) == 0.0


# --------------------------------------------------------------------------- appendix formula
def _min_tangential_fraction(body: Polyhedron, twists: np.ndarray) -> np.ndarray:
    w = twists[:, 3:]
    wn = np.abs(w @ body.face_normals.T) / np.maximum(np.linalg.norm(w, axis=1), 1e-300)[:, None]
    return np.sqrt(np.clip(1 - wn**2, 0, 1)).min(axis=1)


def test_appendix_formula_agrees_away_from_parallel(nonconvex: dict[str, Polyhedron]) -> None:
    rng = np.random.default_rng(23)
    for name, body in nonconvex.items():
        twists = sample_twists(rng, 1000, 6, body.vertices)
        gen = (_min_tangential_fraction(body, twists) > 1e-2) | np.all(twists[:, 3:] == 0, axis=1)
        stable = body.swept_volume_rate(twists[gen])
        np.testing.assert_allclose(
            body.appendix_swept_volume_rate(twists[gen]), stable, rtol=1e-10, err_msg=name
        )


def test_appendix_formula_needs_ccw_edges() -> None:
    """With clockwise facet edges every appendix facet term flips sign."""
    body = Polyhedron.extrude(arrowhead(), 0.2)
    twists = sample_twists(np.random.default_rng(4), 50, 6, body.vertices)
    twists = twists[np.any(twists[:, 3:] != 0, axis=1)]
    ccw = appendix_facet_rates(body.vertices, body.faces, twists)
    reversed_faces = [f[::-1] for f in body.faces]
    cw = appendix_facet_rates(body.vertices, reversed_faces, twists, normals=body.face_normals)
    assert np.all(ccw >= -1e-12)
    np.testing.assert_allclose(cw, -ccw, rtol=1e-9, atol=1e-14)
    # normals from the (reversed) edge order by the right-hand rule: consistent again
    same = appendix_facet_rates(body.vertices, reversed_faces, twists)
    np.testing.assert_allclose(same, ccw, rtol=1e-9, atol=1e-14)


def test_appendix_formula_degrades_near_parallel_omega() -> None:
    """Documented regime: relative error ~1e-16/t² for ω at angle t from a facet normal."""
    cube = Polyhedron.box(1.0, center=(0.4, -0.3, 0.2))
    rng = np.random.default_rng(6)
    errs = {}
    for t in (1e-2, 1e-4, 1e-7):
        w = np.array([t, 0.0, np.sqrt(1 - t * t)])
        twists = np.hstack([rng.normal(size=(500, 3)), rng.uniform(0.1, 3, (500, 1)) * w])
        exact = cube.swept_volume_rate(twists)
        errs[t] = np.max(np.abs(cube.appendix_swept_volume_rate(twists) - exact) / exact)
    assert errs[1e-2] < 1e-11
    assert 1e-11 < errs[1e-4] < 1e-6
    assert errs[1e-7] > 1e-4
    pure = np.hstack([rng.normal(size=(50, 3)), np.zeros((50, 3))])  # ω = 0: parallel branch
    np.testing.assert_allclose(cube.appendix_swept_volume_rate(pure), cube.swept_volume_rate(pure))


# --------------------------------------------------------------------------- symbolic
@pytest.mark.parametrize("kind", [ca.SX, ca.MX])
def test_symbolic_converges_and_is_smooth(kind: type, nonconvex: dict[str, Polyhedron]) -> None:
    rng = np.random.default_rng(31)
    x = kind.sym("xi", 6)
    for name in ("extruded arrowhead", "dented cube"):
        body = nonconvex[name]
        expr = body.swept_volume_rate_symbolic(x, 1e-6)
        fun = ca.Function("g", [x], [expr, ca.jacobian(expr, x), ca.hessian(expr, x)[0]])
        for twist in sample_twists(rng, 40, 6, body.vertices):
            val, jac, hess = (np.asarray(v) for v in fun(twist))
            exact = body.swept_volume_rate(twist)
            assert abs(val.item() - exact) <= 1e-4 * exact, name
            assert np.all(np.isfinite(jac)) and np.all(np.isfinite(hess))


def test_symbolic_error_shrinks_with_smoothing(nonconvex: dict[str, Polyhedron]) -> None:
    body = nonconvex["L-block"]
    twists = sample_twists(np.random.default_rng(32), 40, 6, body.vertices)
    exact = body.swept_volume_rate(twists)
    x = ca.SX.sym("xi", 6)
    errs = []
    for eps in (1e-2, 1e-4, 1e-6):
        fun = ca.Function("g", [x], [body.swept_volume_rate_symbolic(x, eps)])
        errs.append(np.max(np.abs(np.array([float(fun(t)) for t in twists]) - exact) / exact))
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 1e-4
    with pytest.raises(ValueError, match="wrong twist shape"):
        body.swept_volume_rate_symbolic(ca.SX.sym("x", 3), 1e-3)
