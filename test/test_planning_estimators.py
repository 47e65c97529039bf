"""Distance estimators and the motion space: tables, symmetries, the cache, steering, neighbours."""

import numpy as np
import pytest

from msv_planner.metric import path_swept_volume
from msv_planner.planning import (
    MotionSpace,
    TableGrid,
    load_scene,
    make_estimator,
    planning_metric,
)
from msv_planner.planning import estimators as estimators_module
from msv_planner.planning.estimators import ChartDistance, random_pair
from msv_planner.planning.relative import chart_line, relative_coordinates, table_pair
from msv_planner.planning.table import GridTable, periodic_axis
from msv_planner.systems import load_system, wrap_angle

RNG = np.random.default_rng(11)


@pytest.fixture(scope="module")
def arrowhead():
    return load_system("arrowhead")


@pytest.fixture(scope="module")
def msv(arrowhead):
    return planning_metric(arrowhead, "msv")


@pytest.fixture(scope="module")
def table_estimator(arrowhead, msv, cache):
    return make_estimator(arrowhead, msv, TableGrid.coarse(), cache, progress=False)


def test_grid_table_is_exact_on_multilinear_functions():
    axes = (np.array([0.0, 0.5, 2.0]), periodic_axis(4))
    x, y = np.meshgrid(*axes, indexing="ij")
    table = GridTable(axes, (False, True), 2.0 * x + 1.0)
    points = np.c_[RNG.uniform(0, 3, 50), RNG.uniform(-10, 10, 50)]
    assert np.allclose(table(points), 2.0 * points[:, 0] + 1.0)  # extrapolated linearly past 2
    periodic = GridTable(axes, (False, True), np.cos(y) + 0 * x)
    assert np.allclose(periodic(np.array([[1.0, -np.pi], [1.0, np.pi], [1.0, 3 * np.pi]])), -1.0)


def test_one_point_cells_are_the_vectorised_cells_bit_for_bit():
    rng = np.random.default_rng(3)
    table = GridTable(
        (np.linspace(-2.0, 2.0, 21), np.linspace(-1.0, 1.0, 11), periodic_axis(16)),
        (False, False, True),
        rng.random((21, 11, 16)),
    )
    for point in rng.uniform(-7.0, 7.0, (500, 3)):  # inside, before and beyond the grid
        one = table.cells(point)  # the plain-float path
        pair = table.cells(np.vstack([point, point]))  # the numpy path
        for a, b in zip(one, pair):
            assert a.shape == (1, *b.shape[1:])
            np.testing.assert_array_equal(a[0], b[0])


@pytest.mark.parametrize(
    "periodic", [(False, False, True), (False, True, True), (True, True, True)]
)
def test_compiled_interpolation_of_3d_tables_is_that_of_the_cells(periodic):
    """GridTable.__call__ on 3-D tables (the compiled loop) against its weights and corners from
    :meth:`GridTable.cells`: inside, before the first node, beyond the last (extrapolated), many
    periods away; NaN for inf, NaN and angles beyond an exact cell (no out-of-range read)."""
    rng = np.random.default_rng(5)
    axes = tuple(
        periodic_axis(n) if cyclic else np.sort(rng.uniform(-2.0, 2.0, n))
        for n, cyclic in zip((10, 12, 16), periodic)
    )
    table = GridTable(axes, periodic, rng.normal(size=(10, 12, 16)))
    points = rng.uniform(-40.0, 40.0, (3000, 3))
    indices, weights, _ = table.cells(points, coordinates=False)
    expected = np.sum(weights * table.values.ravel()[indices], axis=1)
    np.testing.assert_allclose(table(points), expected, rtol=1e-12, atol=1e-12)
    # inf and NaN, and an angle too large for an exact cell (the last axis is periodic)
    wild = np.array([[np.nan, 0.0, 0.0], [0.0, np.inf, 0.0], [0.0, 0.0, -np.inf], [0, 0, 1e20]])
    assert np.isnan(table(wild)).all()
    assert table(np.empty((0, 3))).shape == (0,)


def test_grid_table_round_trips_through_disk(tmp_path):
    table = GridTable((np.arange(3.0), periodic_axis(4)), (False, True), RNG.normal(size=(3, 4)))
    table.info = {"note": "x"}
    table.save(tmp_path / "t.npz")
    loaded = GridTable.load(tmp_path / "t.npz")
    assert np.array_equal(loaded.values, table.values) and loaded.info == {"note": "x"}


def test_chart_distance_is_the_riemannian_distance(arrowhead):
    metric = planning_metric(arrowhead, "riemannian")
    estimator = make_estimator(arrowhead, metric)
    assert isinstance(estimator, ChartDistance) and estimator.relative_error == 0.0
    nodes = np.array([arrowhead.random_configuration(RNG) for _ in range(20)])
    nodes[:, 2] += 2 * np.pi * RNG.integers(-2, 3, 20)  # unwrapped angles, as in a tree
    q = arrowhead.random_configuration(RNG)
    assert np.allclose(estimator(nodes, q), [metric.dist(n, q) for n in nodes])


def test_table_pairs_have_their_table_coordinates(arrowhead):
    arm = load_system("double_pendulum")
    for system, point in ((arrowhead, [1.2, -2.0, 0.7]), (arm, [0.5, -1.0, 2.5])):
        a, b = table_pair(system, np.array(point))
        assert np.allclose(relative_coordinates(system, a[None], b)[0], point)


def test_table_values_respect_the_symmetries(arrowhead, msv, table_estimator):
    """Grid values filled by symmetry equal direct solves up to the solver's local minima."""
    table = table_estimator.table
    points = table.grid_points()
    ratios = []
    for k in RNG.choice(len(points), 12, replace=False):
        a, b = table_pair(arrowhead, points[k])
        true = msv.geodesic(a, b).length
        ratios.append(table.values.ravel()[k] / true if true > 1e-9 else 1.0)
    assert np.all(np.array(ratios) <= 1 + 1e-6)  # never above a solve: d' is symmetric
    assert np.median(ratios) == pytest.approx(1.0, abs=1e-6)


def test_tabulated_geodesics_match_their_lengths_and_ends(arrowhead, table_estimator):
    """Paths filled through the symmetries still join their node's pair and sweep its d'."""
    table = table_estimator.table
    points = table.grid_points()
    start, nominal = chart_line(arrowhead, points)
    deviation, displacement = table.arrays["deviation"], table.arrays["displacement"]
    fraction = np.linspace(0, 1, deviation.shape[1])[:, None]
    for k in RNG.choice(len(points), 40, replace=False):
        path = start[k] + fraction * displacement[k] + deviation[k]
        end = path[-1] - start[k] - nominal[k]
        assert np.allclose(end[:2], 0, atol=1e-9) and np.isclose(wrap_angle(end[2]), 0, atol=1e-9)
        length = path_swept_volume(arrowhead, path) if np.ptp(path, axis=0).any() else 0.0
        assert length == pytest.approx(table.values.ravel()[k], rel=1e-9, abs=1e-12)


def test_blended_edges_join_the_pair_and_are_near_geodesic(arrowhead, msv, table_estimator):
    rng = np.random.default_rng(1)
    excess = []
    for _ in range(8):
        a, b = random_pair(arrowhead, rng, 2.0)
        path, estimate = table_estimator.edge_path(a, b)
        assert np.allclose(path[0], a)
        end = path[-1] - b
        assert np.allclose(end[:2], 0) and np.isclose(wrap_angle(end[2]), 0)
        assert estimate == pytest.approx(table_estimator(a[None], b)[0])
        excess.append(path_swept_volume(arrowhead, path) / msv.dist(a, b) - 1)
    assert np.median(excess) < 0.1  # coarse test grid; the default grid gives ~1 %


def test_space_uses_tabulated_edges_within_tolerance(arrowhead, msv, table_estimator):
    space = MotionSpace(arrowhead, msv, estimator=table_estimator, edge_tolerance=0.05)
    exact = MotionSpace(arrowhead, msv, estimator=table_estimator, tabulated_edges=False)
    rng = np.random.default_rng(2)
    for _ in range(6):
        a, b = random_pair(arrowhead, rng, 2.0)
        tabulated = space.stats["tabulated"]
        edge = space.edge(a, b)
        if space.stats["tabulated"] > tabulated:
            assert edge.length <= 1.05 * table_estimator(a[None], b)[0] + 1e-6
        assert edge.length <= exact.edge(a, b).length * 1.3
    assert space.stats["tabulated"] + space.stats["solved"] == 6
    assert exact.stats == {"tabulated": 0, "solved": 6, "solved from table": 0}


def test_table_estimator_error_is_measured_and_small(arrowhead, msv, table_estimator):
    info = table_estimator.table.info
    assert info["validation_pairs"] == TableGrid.coarse().validation_pairs
    assert 0 < table_estimator.relative_error == info["p90_relative_error"] < 0.3
    rng = np.random.default_rng(0)
    errors = []
    for _ in range(6):
        a, b = random_pair(arrowhead, rng, 3.0)
        errors.append(abs(table_estimator(a[None], b)[0] / msv.dist(a, b) - 1))
    assert np.median(errors) < 0.2


def test_the_table_comes_from_the_cache(arrowhead, msv, cache, table_estimator, monkeypatch):
    def fail(*args, **kwargs):
        raise AssertionError("the table was rebuilt")

    monkeypatch.setattr(estimators_module, "build_table", fail)
    again = make_estimator(arrowhead, msv, TableGrid.coarse(), cache, progress=False)
    assert np.array_equal(again.table.values, table_estimator.table.values)


def test_nearest_neighbour_query_on_5000_nodes_reads_the_table_at_few_nodes(
    arrowhead, msv, table_estimator, monkeypatch
):
    """What makes a query fast: a lower bound of every node's estimate from the distance of the
    positions alone (no trig, no table read), then table reads only where the bound does not rule
    a node out; the answer is the full scan's node, excluded nodes passed over."""
    space = load_scene("random_boxes").space(msv, estimator=table_estimator)
    index = space.nearest_neighbors()
    for _ in range(5000):
        index.add(space.sample(RNG))
    samples = [space.sample(RNG) for _ in range(50)]
    batches, estimate = [], space.estimate
    monkeypatch.setattr(space, "estimate", lambda a, b: batches.append(len(a)) or estimate(a, b))
    for k, q in enumerate(samples):
        exclude = None if k % 2 else RNG.random(5000) < 0.5
        batches.clear()
        i, value = index.nearest(q, exclude)
        assert sum(batches) < 500  # the seeds' estimates, then the survivors'
        table = table_estimator(index.nodes, q)
        if exclude is not None:
            table = np.where(exclude, np.inf, table)
        assert i == int(np.argmin(table)) and value == np.min(table)


def test_table_lower_bounds_hold_everywhere(arrowhead, table_estimator):
    """TableEstimator.lower_bounds below the estimate at random pairs near and far (beyond the
    table's last radius, where it extrapolates), and GridTable.lower_bounds below the table on
    a table whose every axis is periodic."""
    nodes = np.c_[RNG.uniform(-9, 9, (4000, 2)), RNG.uniform(-np.pi, np.pi, 4000)]
    for q in RNG.uniform(-3, 3, (20, 3)):
        bounds, values = table_estimator.lower_bounds(nodes, q), table_estimator(nodes, q)
        assert np.all(bounds <= values + 1e-12 * np.abs(values))
    axes = tuple(periodic_axis(n) for n in (8, 10, 12))
    table = GridTable(axes, (True, True, True), RNG.normal(size=(8, 10, 12)))
    points = RNG.uniform(-20, 20, (5000, 3))
    assert np.all(table.lower_bounds(points[:, 0]) <= table(points) + 1e-12)
    with pytest.raises(ValueError, match="periodic"):
        GridTable(axes, (True, False, True), table.values).lower_bounds(points[:, 0])


def test_steer_truncates_by_metric_length(arrowhead, msv, table_estimator):
    space = load_scene("random_boxes").space(msv, estimator=table_estimator)
    a, b = np.array([0.0, 0.0, 0.0]), np.array([2.0, 1.0, 2.0])
    edge = space.edge(a, b)
    assert edge.length == pytest.approx(path_swept_volume(arrowhead, edge.path))
    short = space.steer(a, b, 0.3)
    assert not short.reached and short.length == pytest.approx(0.3)
    assert path_swept_volume(arrowhead, short.path) == pytest.approx(0.3, rel=1e-6)
    assert space.steer(a, b, 10.0) is edge and edge.reached
    pieces = space.split(edge, 0.3)
    assert sum(p.length for p in pieces) == pytest.approx(edge.length)
    assert all(p.length <= 0.3 + 1e-9 for p in pieces) and pieces[-1].reached
    for first, second in zip(pieces, pieces[1:]):
        assert np.allclose(first.path[-1], second.path[0])
    assert np.allclose(pieces[-1].path[-1], edge.path[-1])


def test_solve_edge_replaces_a_tabulated_edge_by_the_solved_geodesic(
    arrowhead, msv, table_estimator
):
    """solve_edge polishes the blend into the metric's geodesic between the same ends (no longer,
    close to a full solve), which the memo then returns; pieces and cuts keep the flag; edges
    that are not tabulated come back as they are."""
    space = load_scene("random_boxes").space(msv, estimator=table_estimator)
    a, b = np.array([0.0, 0.0, 0.0]), np.array([2.0, 1.0, 2.0])
    blend = space.edge(a, b)
    assert blend.tabulated and space.truncate(blend, 0.3).tabulated
    assert all(piece.tabulated for piece in space.split(blend, 0.3))
    solved = space.solve_edge(a, b)
    assert not solved.tabulated and solved.success and space.stats["solved from table"] == 1
    assert np.allclose(solved.path[0], a) and np.allclose(solved.path[-1], blend.path[-1])
    assert solved.length <= blend.length + 1e-9
    assert solved.length == pytest.approx(msv.dist(a, b), rel=0.02)
    assert space.edge(a, b) is solved and space.solve_edge(a, b) is solved
    riemannian = load_scene("random_boxes").space(planning_metric(arrowhead, "riemannian"))
    line = riemannian.edge(a, b)
    assert not line.tabulated and riemannian.solve_edge(a, b) is line
    with pytest.raises(ValueError, match="edge_deviation"):
        load_scene("random_boxes").space(msv, estimator=table_estimator, edge_deviation=-1.0)


def test_planar_arms_without_a_table_get_the_line_estimator():
    # a three-joint arm has no 3-D table: it ranks and steers by straight joint segments, as the
    # UR5 does (solving a geodesic per tree node to rank neighbours found no path in 300 s)
    arm = load_system("triple_pendulum")
    space = MotionSpace(arm, planning_metric(arm, "msv"))
    assert isinstance(space.estimator, estimators_module.LineSweepEstimator)
    assert space.steering == "line"


# ----------------------------------------------------------------------------- spatial arms
@pytest.fixture(scope="module")
def ur5():
    return load_system("ur5")


def segment_pair(system, rng, length):
    a = rng.uniform(-np.pi, np.pi, system.nq)
    direction = rng.normal(size=system.nq)
    return a, a + length * direction / np.linalg.norm(direction)


def test_ur5_gets_the_line_estimator_and_straight_steering(ur5):
    msv_space = MotionSpace(ur5, planning_metric(ur5, "msv"))
    assert isinstance(msv_space.estimator, estimators_module.LineSweepEstimator)
    assert msv_space.steering == "line" and msv_space.refine == 0
    # quadrature, K = 2 vs 64 steps, on pairs across the +-2 pi limits (long segments: ~11 %)
    assert 0 < msv_space.estimator.relative_error < 0.2
    riemannian_space = MotionSpace(ur5, planning_metric(ur5, "riemannian"))
    assert isinstance(riemannian_space.estimator, ChartDistance)
    assert riemannian_space.steering == "geodesic"
    with pytest.raises(ValueError, match="steering"):
        MotionSpace(ur5, planning_metric(ur5, "msv"), steering="spline")


def test_line_estimate_is_the_swept_volume_of_the_line_edge(ur5):
    space = MotionSpace(ur5, planning_metric(ur5, "msv"))
    rng = np.random.default_rng(4)
    q = rng.uniform(-np.pi, np.pi, 6)
    directions = rng.normal(size=(6, 6))
    lengths = np.array([0.1, 0.3, 1.0] * 2)[:, None]  # rad: the K = 2 rule is within 0.2 % here
    nodes = q - lengths * directions / np.linalg.norm(directions, axis=1, keepdims=True)
    estimates = space.estimate(nodes, q)
    for node, estimate in zip(nodes, estimates):
        edge = space.edge(node, q)
        assert np.allclose(edge.path[0], node) and edge.reached
        assert np.allclose(wrap_angle(edge.path[-1] - q), 0.0, atol=1e-12)
        assert np.allclose(np.diff(edge.path, 2, axis=0), 0.0, atol=1e-12)  # a straight line
        assert edge.length == pytest.approx(path_swept_volume(ur5, edge.path), rel=1e-9)
        assert estimate == pytest.approx(edge.length, rel=0.005)
    assert space.stats == {"line": len(nodes)}
    step = space.steer(nodes[1], q, 0.3 * estimates[1])
    assert not step.reached and step.length == pytest.approx(0.3 * estimates[1])


def test_line_estimate_bounds_the_solved_d_prime_from_above_and_nearly_meets_it(ur5):
    """Measured error of the line estimate against solved d' (planning options, M = 12)."""
    metric = planning_metric(ur5, "msv")
    estimator = estimators_module.LineSweepEstimator(ur5)
    rng = np.random.default_rng(8)
    for length in (0.1, 0.3):  # RRT step lengths (rad)
        a, b = segment_pair(ur5, rng, length)
        solved = metric.geodesic(a, b)
        fine = estimator.segment_sweep(a[None], b, 64)[0]
        excess = fine / solved.length - 1
        print(
            f"chart length {length} rad: d' {solved.length:.5f} m^3, line {fine:.5f} ({excess:+.2%})"
        )
        assert solved.success
        assert -0.01 < excess < 0.10


# ----------------------------------------------------------------------------- issue 14
def test_cached_tables_record_what_they_were_built_for_and_are_checked(
    arrowhead, msv, cache, table_estimator, tmp_path
):
    from msv_planner.planning.estimators import InvalidTable, load_table, table_path

    grid = TableGrid.coarse()
    path = table_path(arrowhead, msv, grid, cache)
    table = load_table(path, arrowhead, msv, grid)
    assert table.info["built_for"]["system"] == "arrowhead"
    assert table.info["built_for"]["metric"][0] == "msv"
    rod = load_system("rod")
    with pytest.raises(InvalidTable, match="built for another system"):
        load_table(path, rod, planning_metric(rod, "msv"), grid)  # arrowhead's under rod's name
    with pytest.raises(InvalidTable, match="built for another grid"):
        load_table(path, arrowhead, msv, TableGrid(radii=(0.0, 1.0), angles=8))
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(path.read_bytes()[:1000])
    with pytest.raises(InvalidTable, match="unreadable"):
        load_table(truncated, arrowhead, msv, grid)
    # make_estimator rebuilds a bad cached table, says why once, and overwrites it
    copy = tmp_path / "cache"
    bad = table_path(arrowhead, msv, grid, copy)
    bad.parent.mkdir(parents=True)
    bad.write_bytes(b"garbage")
    reasons = []
    make_estimator(arrowhead, msv, grid, copy, progress=False, on_invalid=reasons.append)
    assert len(reasons) == 1 and "unreadable" in reasons[0]
    load_table(bad, arrowhead, msv, grid)


def test_se3_bodies_get_line_estimates_that_are_the_swept_volume_of_the_line_edge():
    rod3d = load_system("rod3d")
    space = MotionSpace(rod3d, planning_metric(rod3d, "msv"))
    assert isinstance(space.estimator, estimators_module.SE3LineSweepEstimator)
    assert space.steering == "line" and 0 < space.estimator.relative_error < 0.05
    rng = np.random.default_rng(5)
    nodes = np.array([rod3d.random_configuration(rng, [-1] * 7, [1] * 7) for _ in range(5)])
    q = rod3d.random_configuration(rng, [-1] * 7, [1] * 7)
    estimates = space.estimate(nodes, q)
    for node, estimate in zip(nodes, estimates):
        edge = space.edge(node, q)
        assert edge.length == pytest.approx(path_swept_volume(rod3d, edge.path), rel=1e-9)
        assert estimate == pytest.approx(edge.length, rel=0.02)
    riemannian = MotionSpace(rod3d, planning_metric(rod3d, "riemannian"))
    exact = [planning_metric(rod3d, "riemannian").dist(n, q) for n in nodes]
    np.testing.assert_allclose(riemannian.estimate(nodes, q), exact, rtol=1e-9)


def test_a_table_of_a_polished_or_ipopt_metric_is_another_table():
    """The cache key holds every metric option the values depend on: a table built by the default
    metric is never served to ``polish=True`` or ``solver="ipopt"`` (nor the other way)."""
    from msv_planner.metric import make_metric
    from msv_planner.planning.estimators import table_path
    from msv_planner.systems import load_system

    system = load_system("rod")
    paths = {
        table_path(system, make_metric(system, "msv", **options), TableGrid.coarse())
        for options in ({}, {"polish": True}, {"solver": "ipopt"})
    }
    assert len(paths) == 3
