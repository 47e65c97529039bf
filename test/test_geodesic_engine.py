"""The default geodesic engine (batched Newton): global minima, honest lengths, batches, bounds."""

from __future__ import annotations

import numpy as np
import pytest

import msv_planner as msv
from msv_planner.metric import SweptVolumeMetric, path_swept_volume, swept_volume
from msv_planner.metric.bounds import turning_rates
from msv_planner.metric.newton import NewtonSolver
from msv_planner.metric.swept_volume import NEWTON_REFINE, NEWTON_SCREEN
from msv_planner.systems import load_system

RIGID = ["rod", "arrowhead", "bracket"]


def _random_pair(system, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Two random configurations, angles within [-pi, pi] (the UR5's +-2 pi joints too)."""
    rng = np.random.default_rng(seed)
    lower = np.maximum(np.where(np.isfinite(system.lower), system.lower, -np.pi), -np.pi)
    upper = np.minimum(np.where(np.isfinite(system.upper), system.upper, np.pi), np.pi)
    return (
        system.random_configuration(rng, lower, upper),
        system.random_configuration(rng, lower, upper),
    )


TRANSLATIONS = [0.2, 0.6, 1.0, 1.5]


def _multistart_reference(metric: SweptVolumeMetric, goal: np.ndarray, steps: int = 20) -> float:
    """Best d' from the identity to ``goal`` over 25 heading bumps (-1.5..1.5 rad) and both lifts,
    each solved at full M through the whole continuation: an exhaustive multi-start."""
    system = metric.system
    solver = NewtonSolver(system)
    t = np.linspace(0.0, 1.0, steps + 1)[:, None]
    guesses = []
    for lifted in metric.chart.lifts(np.zeros(3), goal):
        line = t * lifted
        for beta in np.linspace(-1.5, 1.5, 25):
            guesses.append(line + np.sin(np.pi * t) * np.array([0.0, 0.0, beta]))
    paths = np.array(guesses)
    scale = metric._reference_speed(t * goal)
    solved, converged, _, _ = solver.solve(paths, scale, NEWTON_SCREEN + NEWTON_REFINE)
    return min(path_swept_volume(system, p) for p, ok in zip(solved, converged) if ok)


@pytest.mark.parametrize("name", RIGID)
def test_pure_translations_reach_the_multistart_optimum(name):
    metric = SweptVolumeMetric(load_system(name))
    for distance in TRANSLATIONS:
        for axis in (0, 1):
            goal = np.zeros(3)
            goal[axis] = distance
            found = metric.geodesic(np.zeros(3), goal)
            assert found.success
            reference = _multistart_reference(metric, goal)
            assert found.length <= reference * 1.005, (name, distance, axis)


def test_a_sideways_slide_turns_the_rod_as_the_turnpike_does():
    # the straight slide of 0.6 sweeps 0.6; turning to slide along the axis sweeps about 0.444
    rod = SweptVolumeMetric(load_system("rod"))
    result = rod.geodesic([0.0, 0.0, 0.0], [0.0, 0.6, 0.0])
    assert result.length == pytest.approx(0.4443, rel=2e-3)
    assert np.abs(result.path[:, 2]).max() > 0.3  # the rod turned on the way


@pytest.mark.parametrize("name", RIGID)
def test_d_prime_is_continuous_at_zero_heading_change(name):
    # |d'(a, b) - d'(a, b')| <= d'(b, b') <= the swept area of turning b into b' in place: the
    # solver's answers at a heading change of 0 and 0.01 may differ by that much and no more
    metric = SweptVolumeMetric(load_system(name))
    turn = metric.system.swept_volume_rate(np.zeros(3), np.array([0.0, 0.0, 0.01]))
    for distance in (0.3, 0.8):
        for axis in (0, 1):
            goal = np.zeros(3)
            goal[axis] = distance
            flat = metric.dist(np.zeros(3), goal)
            goal[2] = 0.01
            turned = metric.dist(np.zeros(3), goal)
            assert abs(turned - flat) <= turn + 1e-3 * flat, (distance, axis)
            assert abs(turned - flat) <= 1e-2 * flat or axis == 0  # sideways: within 1 %


@pytest.mark.parametrize("name", ["rod", "arrowhead"])
def test_rigid_d_prime_does_not_grow_with_more_steps(name):
    system = load_system(name)
    metric = SweptVolumeMetric(system)
    rng = np.random.default_rng(3)
    for _ in range(3):
        a, b = system.random_configuration(rng), system.random_configuration(rng)
        coarse = metric.geodesic(a, b, steps=20).length
        fine = metric.geodesic(a, b, steps=80).length
        assert fine <= coarse * (1 + 5e-4)


@pytest.mark.parametrize("name", ["rod", "double_pendulum"])
def test_default_solver_is_never_above_ipopt(name):
    system = load_system(name)
    newton, ipopt = SweptVolumeMetric(system), SweptVolumeMetric(system, solver="ipopt")
    rng = np.random.default_rng(11)
    for _ in range(4):
        a, b = system.random_configuration(rng), system.random_configuration(rng)
        reference = ipopt.geodesic(a, b)
        assert reference.success
        assert newton.geodesic(a, b).length <= reference.length * (1 + 1e-3)


@pytest.mark.parametrize("name", ["arrowhead", "double_pendulum"])
def test_d_prime_is_symmetric(name):
    system = load_system(name)
    metric = SweptVolumeMetric(system)
    rng = np.random.default_rng(5)
    for _ in range(4):
        a, b = system.random_configuration(rng), system.random_configuration(rng)
        assert metric.dist(a, b) == pytest.approx(metric.dist(b, a), rel=5e-3)


@pytest.mark.parametrize("name", ["triple_pendulum", "ur5"])
def test_arm_lengths_are_the_exact_action_of_their_paths(name):
    system = load_system(name)
    metric = SweptVolumeMetric(system, steps=10)
    a, b = _random_pair(system, seed=2)
    result = metric.geodesic(a, b)
    fine = 0.0
    for q0, q1 in zip(result.path, result.path[1:]):
        w = system.difference(q0, q1)
        for t in (np.arange(64) + 0.5) / 64:
            fine += system.swept_volume_rate(system.integrate(q0, t * w), w) / 64
    assert result.length == pytest.approx(fine, rel=1e-3)
    assert np.array_equal(result.path[0], a) and np.array_equal(result.path[-1], b)


def test_batches_give_the_same_geodesics_as_single_calls():
    system = load_system("arrowhead")
    metric = SweptVolumeMetric(system)
    rng = np.random.default_rng(8)
    starts = np.array([system.random_configuration(rng) for _ in range(5)])
    goals = np.array([system.random_configuration(rng) for _ in range(5)])
    batched = metric.geodesics(starts, goals)
    for a, b, result in zip(starts, goals, batched):
        single = metric.geodesic(a, b)
        assert result.length == pytest.approx(single.length, rel=1e-12)
        assert np.allclose(result.path, single.path, atol=1e-12)
    values = msv.distances(system, starts, goals)
    assert values.shape == (5,)
    assert np.allclose(values, [r.length for r in batched], rtol=1e-12)
    # a single start broadcasts against many goals
    assert np.allclose(
        metric.dist_many(starts[0], goals[:2]), [metric.dist(starts[0], g) for g in goals[:2]]
    )


def test_batched_distances_refuse_mismatched_or_bad_rows():
    with pytest.raises(ValueError, match="pair up"):
        msv.distances("rod", np.zeros((2, 3)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="NaN or inf"):
        msv.distances("rod", np.zeros((1, 3)), np.array([[np.nan, 0.0, 0.0]]))


def test_auto_steps_stop_when_d_prime_settles():
    metric = SweptVolumeMetric(load_system("double_pendulum"))
    result = metric.geodesic([0.3, -0.2], [2.0, -1.0], steps="auto")
    assert result.success
    steps = len(result.path) - 1
    assert steps in (20, 40, 80, 160)
    coarser = metric.geodesic([0.3, -0.2], [2.0, -1.0], steps=steps // 2)
    assert abs(result.length - coarser.length) <= 2e-3 * coarser.length
    with pytest.raises(ValueError, match="Newton"):
        SweptVolumeMetric(load_system("rod"), solver="ipopt").geodesic(
            [0, 0, 0], [1, 0, 0], steps="auto"
        )


@pytest.mark.parametrize("name", ["rod", "double_pendulum", "rod3d", "ur5"])
def test_every_system_has_a_lower_bound_below_its_length(name):
    system = load_system(name)
    metric = SweptVolumeMetric(system, steps=8)
    a, b = _random_pair(system, seed=4)
    result = metric.geodesic(a, b)
    assert result.lower_bound is not None and result.upper_bound is not None
    assert 0.0 < result.lower_bound <= result.length <= result.upper_bound * (1 + 1e-9)


def test_polish_without_the_newton_solver_is_refused():
    with pytest.raises(ValueError, match="polish"):
        SweptVolumeMetric(load_system("rod"), solver="ipopt", polish=True)


def test_unknown_solver_is_refused():
    with pytest.raises(ValueError, match="unknown solver"):
        SweptVolumeMetric(load_system("rod"), solver="lbfgs")


def test_a_solver_that_cannot_be_compiled_falls_back_to_ipopt(monkeypatch, tmp_path, caplog):
    from msv_planner.metric import newton

    monkeypatch.setenv(newton.SOLVER_CACHE_ENV, str(tmp_path / "solvers"))
    monkeypatch.setenv(newton.COMPILER_ENV, str(tmp_path / "no-such-compiler"))
    monkeypatch.setattr(newton.tempfile, "gettempdir", lambda: str(tmp_path / "tmp"))
    metric = SweptVolumeMetric(load_system("rod"))
    with caplog.at_level("WARNING"):
        result = metric.geodesic([0.0, 0.0, 0.0], [1.0, 0.0, 0.5])
    assert result.success and metric.solver == "ipopt"
    assert "using the IPOPT solver instead" in caplog.text


def test_turning_rate_of_the_rod_is_its_closed_form():
    # a 1 x 0.1 rectangle turning about its centre: half the boundary flux, 2 (1/4 + 1/400) / 2
    rates = turning_rates(load_system("rod"))
    assert rates.rate[0] == pytest.approx(0.2525, rel=2e-3)
    assert rates.rate[0] <= 0.2525
    assert turning_rates(load_system("rod3d")) is None


@pytest.mark.parametrize("name", ["arrowhead", "double_pendulum"])
def test_turning_rate_is_below_every_turning_twist(name):
    system = load_system(name)
    rates = turning_rates(system)
    rng = np.random.default_rng(3)
    for rate, body in zip(rates.rate, system.bodies):
        centres = rng.uniform(-2, 2, size=(200, 2))
        twists = np.column_stack([centres, np.ones(200)])
        assert rate <= body.shape.swept_volume_rate(twists).min()


@pytest.mark.parametrize("name", ["rod", "arrowhead", "double_pendulum", "triple_pendulum"])
def test_lift_pruning_keeps_d_prime_and_bounds_the_winning_lift(name, monkeypatch):
    system = load_system(name)
    pairs = [_random_pair(system, seed) for seed in range(8)]
    starts, goals = np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])
    pruned = SweptVolumeMetric(system).geodesics(starts, goals)
    rates = turning_rates(system)
    for result in pruned:  # the path's own net turning (its lift), in user coordinates
        floor = rates.lower_bounds(result.path[0], result.path[-1])[0]
        assert 0 < floor <= result.length * (1 + 1e-9)
    monkeypatch.setattr(swept_volume, "LIFT_SLACK", np.inf)  # every lift screened and refined,
    monkeypatch.setattr(swept_volume, "ARM_LIFT_MARGIN", np.inf)  # arms' far lifts included
    exhaustive = SweptVolumeMetric(system).geodesics(starts, goals)
    for kept, every in zip(pruned, exhaustive):
        assert kept.length == pytest.approx(every.length, rel=1e-9)


@pytest.mark.parametrize("name", ["rod", "triple_pendulum"])
def test_the_second_screening_round_skips_lifts_the_first_round_rules_out(name, monkeypatch):
    system = load_system(name)
    pairs = [_random_pair(system, seed) for seed in range(8)]
    starts, goals = np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])
    two_rounds = SweptVolumeMetric(system).geodesics(starts, goals)
    every_lift_first = lambda lifts, sweeps: {(i, li) for i, li, _ in lifts}  # noqa: E731
    monkeypatch.setattr(swept_volume, "_most_promising_lifts", every_lift_first)
    one_round = SweptVolumeMetric(system).geodesics(starts, goals)
    for two, one in zip(two_rounds, one_round):
        assert two.length == one.length  # each problem is solved on its own: bit for bit
    assert sum(len(r.candidates) for r in two_rounds) < sum(len(r.candidates) for r in one_round)


def test_the_global_minima_check_compares_with_a_wider_search(capsys):
    from msv_planner.experiments import global_minima

    row = global_minima.compare("rod", pairs=3, steps=8, perturbations=1, seed=5)
    assert row["pairs"] == 3 and 0.0 <= row["mean"] <= row["max"]
    assert row["above_1e-3"] <= row["above_1e-4"] <= row["exhaustive_below_default"] <= 3
    global_minima.main(["--systems", "rod", "--pairs", "2", "--steps", "6"])
    assert "rod" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        global_minima.main(["--pairs", "0"])


@pytest.mark.parametrize("name", ["rod", "double_pendulum", "triple_pendulum", "ur5"])
def test_screening_rule_is_coarser_for_two_joint_planar_arms_only(name):
    # two-joint planar arms screen with the 2-point rule (a different problem: other iterates), the
    # others with their one rule (the same iterates); either way the paths keep their ends
    system = load_system(name)
    metric = SweptVolumeMetric(system)
    solver = NewtonSolver(system)
    a, b = _random_pair(system, 4)
    start, goal = metric.chart.endpoints(a, b)
    line = metric.chart.line(start, goal, 8)
    bump = np.sin(np.pi * np.linspace(0.0, 1.0, 9))[:, None] * 0.3
    paths = np.array([line, np.clip(line + bump, system.lower, system.upper)])
    stage = ((1e-1, 1e-2, 5, 1e-5),)
    fine, _, _, _ = solver.solve(paths, 0.1, stage)
    coarse, _, _, _ = solver.solve(paths, 0.1, stage, screening=True)
    np.testing.assert_array_equal(coarse[:, [0, -1]], paths[:, [0, -1]])
    differs = not np.allclose(fine, coarse, rtol=0, atol=1e-12)
    assert differs == (system.planar and not system.is_rigid_body and system.nv <= 2)


def test_the_action_objective_is_the_sum_of_step_sweeps():
    """``solve(..., action=True)`` minimises ``sum_k L_k``: the objective it reports is the
    path's action (up to the smoothing), and no M-step path it returns sweeps more than its
    energy-minimising start."""
    system = load_system("double_pendulum")
    solver = NewtonSolver(system)
    a, b = _random_pair(system, seed=4)
    line = np.linspace(a, b, 21)[None]
    energy_path, _, _, _ = solver.solve(line, np.array([1.0]), NEWTON_REFINE)
    action_path, _, _, objective = solver.solve(
        energy_path, np.array([1.0]), NEWTON_REFINE[-1:], action=True
    )
    assert objective[0] == pytest.approx(solver.actions(action_path)[0], rel=1e-5)
    assert solver.actions(action_path)[0] < solver.actions(energy_path)[0]
    assert np.array_equal(action_path[0, [0, -1]], line[0, [0, -1]])


def test_polish_lowers_arm_d_prime_and_keeps_it_the_exact_action():
    system = load_system("double_pendulum")
    plain, polished = SweptVolumeMetric(system), SweptVolumeMetric(system, polish=True)
    lowered = 0
    for seed in range(4):
        a, b = _random_pair(system, seed=seed)
        before, after = plain.geodesic(a, b), polished.geodesic(a, b)
        assert after.length <= before.length
        lowered += after.length < before.length * (1 - 1e-5)
        assert after.length == pytest.approx(path_swept_volume(system, after.path), rel=1e-9)
        assert np.array_equal(after.path[0], a)
        assert np.allclose(system.difference(b, after.path[-1]), 0.0, atol=1e-12)
    assert lowered >= 3
    warm = polished.geodesic(a, b, guess=before.path)
    assert warm.length <= plain.geodesic(a, b, guess=before.path).length


def test_polished_legs_at_half_the_steps_never_beat_the_polished_whole():
    """With ``polish``, d'(a, c) at M is the least action of an M-step path, and the two M/2-step
    legs through b make one: the double-pendulum triplet whose unequal legs beat the energy
    minimiser (915 of the triangle experiment's seed 0, +0.04 % without polish) holds."""
    from msv_planner.experiments.triangle import check_triplets

    [row] = check_triplets("double_pendulum", 0, [915], 20, consistent=True, polish=True)
    assert row["holds"] == 1
    [plain] = check_triplets("double_pendulum", 0, [915], 20, consistent=True)
    assert row["d_ac"] < plain["d_ac"]


@pytest.mark.parametrize("name", ["rod", "triple_pendulum"])
def test_the_eps_predictor_saves_sharp_iterations_and_keeps_the_solution(name):
    """Stages solved in one call start from the last two stages' solutions extrapolated in eps;
    one stage per call has no history, so no prediction: the same stationary points (energy to
    1e-6), fewer Newton iterations in the sharp stages. ``prior`` hands the history on."""
    system = load_system(name)
    solver = NewtonSolver(system)
    metric = SweptVolumeMetric(system)
    paths, scales = [], []
    for seed in range(6):
        a, b = _random_pair(system, seed)
        start, goal = metric.chart.endpoints(a, b)
        line = metric.chart.line(start, goal, 20)
        paths.append(line)
        scales.append(metric._reference_speed(line))
    paths, scales = np.array(paths), np.array(scales)
    split = swept_volume.REFINE_SPLIT
    smooth, _, _, _ = solver.solve(paths, scales, NEWTON_REFINE[:split])
    sharp = NEWTON_REFINE[split:]
    predicted, done, iterations, energy = solver.solve(
        smooth, scales, sharp, prior=NEWTON_REFINE[split - 1][:2]
    )
    unprimed, _, unprimed_iterations, unprimed_energy = solver.solve(smooth, scales, sharp)
    plain, plain_iterations, plain_energy = smooth, 0, None
    for stage in sharp:
        plain, _, more, plain_energy = solver.solve(plain, scales, (stage,))
        plain_iterations = plain_iterations + more
    assert done.all()
    np.testing.assert_allclose(energy, plain_energy, rtol=1e-6)
    np.testing.assert_allclose(unprimed_energy, plain_energy, rtol=1e-6)
    assert iterations.sum() < unprimed_iterations.sum() <= plain_iterations.sum()


def test_batched_resampling_is_linear_interpolation_of_each_path():
    rng = np.random.default_rng(3)
    paths = rng.normal(size=(4, 9, 3))
    for steps in (1, 8, 20, 33):
        resampled = swept_volume._resample(paths, steps)
        old, new = np.linspace(0.0, 1.0, 9), np.linspace(0.0, 1.0, steps + 1)
        for path, out in zip(paths, resampled):
            expected = np.column_stack([np.interp(new, old, column) for column in path.T])
            np.testing.assert_allclose(out, expected, atol=1e-14)
            np.testing.assert_allclose(swept_volume._resample(path, steps), out, atol=1e-15)


@pytest.mark.parametrize("name", ["rod", "rod3d", "triple_pendulum"])
def test_batched_chart_lines_are_each_pairs_line(name):
    system = load_system(name)
    metric = SweptVolumeMetric(system)
    starts, goals = [], []
    for seed in range(4):
        start, goal = metric.chart.endpoints(*_random_pair(system, seed))
        starts.append(start)
        goals.append(goal)
    lines = metric.chart.lines(np.array(starts), np.array(goals), 8)
    for start, goal, line in zip(starts, goals, lines):
        np.testing.assert_allclose(line, metric.chart.line(start, goal, 8), atol=1e-15)
        np.testing.assert_array_equal(line[0], start)


@pytest.mark.parametrize("name", ["rod", "rod3d", "triple_pendulum"])
def test_actions_of_every_step_count_are_the_exact_path_actions(name):
    # the driver evaluates the steps MSV_LANES at a time: M = 1 .. 9 fills every lane pattern,
    # the last chunk partly filled included
    system = load_system(name)
    metric = SweptVolumeMetric(system)
    solver = NewtonSolver(system)
    start, goal = metric.chart.endpoints(*_random_pair(system, 3))
    for steps in range(1, 10):
        line = metric.chart.line(start, goal, steps)
        bump = 0.2 * np.sin(np.pi * np.linspace(0.0, 1.0, steps + 1))[:, None]
        paths = np.array([line, line + bump])
        exact = [path_swept_volume(system, metric.chart.configurations(p)) for p in paths]
        np.testing.assert_allclose(solver.actions(paths), exact, rtol=1e-10)


@pytest.mark.parametrize("name", ["rod", "double_pendulum"])
def test_lane_steps_solve_as_the_scalar_steps_do(name, monkeypatch, tmp_path, caplog):
    # the same problems through a library with lane copies of the step functions (the default)
    # and one without (what a source the lane rewrite refuses gets): the same solutions, iteration
    # counts and actions; the double pendulum also has the screening rule's functions
    from msv_planner.metric import lanes, newton

    system = load_system(name)
    metric = SweptVolumeMetric(system)
    lane_solver = NewtonSolver(system)
    monkeypatch.setenv(newton.SOLVER_CACHE_ENV, str(tmp_path / "solvers"))
    monkeypatch.setattr(newton.tempfile, "gettempdir", lambda: str(tmp_path / "tmp"))

    def refuse(source, names):
        raise ValueError("refused by the test")

    monkeypatch.setattr(newton, "lane_source", refuse)
    with caplog.at_level("WARNING"):
        scalar_solver = NewtonSolver(system)
    assert "the step functions stay scalar (refused by the test)" in caplog.text
    assert "#define MSV_LANES" not in newton._generated_source(system)
    monkeypatch.setattr(newton, "lane_source", lanes.lane_source)
    assert "#define MSV_LANES" in newton._generated_source(system)
    paths, scales = [], []
    for seed in range(3):
        start, goal = metric.chart.endpoints(*_random_pair(system, seed))
        for steps in (7, 12):
            line = metric.chart.line(start, goal, steps)
            paths.append(line)
            scales.append(metric._reference_speed(line))
    for screening in (True, False):
        for path, scale in zip(paths, scales):
            stages = NEWTON_SCREEN + NEWTON_REFINE
            a, ok_a, it_a, j_a = lane_solver.solve(path[None], scale, stages, screening=screening)
            b, ok_b, it_b, j_b = scalar_solver.solve(path[None], scale, stages, screening=screening)
            np.testing.assert_allclose(a, b, atol=1e-7)
            np.testing.assert_allclose(j_a, j_b, rtol=1e-9)
            assert abs(int(it_a[0]) - int(it_b[0])) <= 2 and ok_a[0] == ok_b[0]
            np.testing.assert_allclose(lane_solver.actions(a), scalar_solver.actions(a), rtol=1e-12)


def test_the_lane_rewrite_refuses_code_it_does_not_know():
    from msv_planner.metric.lanes import lane_source

    head = (
        "static int casadi_f0(const casadi_real** arg, casadi_real** res, casadi_int* iw, "
        "casadi_real* w, int mem) {\n"
    )
    wrapper = (
        "CASADI_SYMBOL_EXPORT int step_val(const casadi_real** arg, casadi_real** res, "
        "casadi_int* iw, casadi_real* w, int mem){\n  return casadi_f0(arg, res, iw, w, mem);\n}\n"
    )
    plain = head + "  casadi_real a0;\n  a0=arg[0]? arg[0][1] : 0;\n  a0=sqrt(a0);\n"
    plain += "  if (res[0]!=0) res[0][0]=a0;\n  return 0;\n}\n" + wrapper
    rewritten = lane_source(plain, ("step_val",))
    assert "a0=arg[0][1];" in rewritten and "a0=msv_vsqrt(a0);" in rewritten
    with pytest.raises(ValueError, match="no generated function"):
        lane_source(plain, ("step_hes",))
    for construct in ("  a0=w[0];\n", "  a0=tanh(a0);\n", "  for (i=0; i<3; ++i) a0+=a0;\n"):
        with pytest.raises(ValueError, match="cannot rewrite"):
            lane_source(plain.replace("  a0=sqrt(a0);\n", construct), ("step_val",))


def test_lane_sine_and_cosine_agree_with_libm(tmp_path):
    """The lanes' own sin and cos (range reduction and fdlibm's kernels) against libm's (numpy's),
    compiled as the solvers are: within 2 ulp where |x| <= 8e5, near-zero values near multiples
    of pi / 2 included; libm's values beyond the reduction's range, at inf and NaN."""
    import ctypes
    import subprocess

    from msv_planner.metric.lanes import lane_flags, lane_source
    from msv_planner.metric.newton import MATH_FLAGS

    lanes, flags = lane_flags()
    source = f"#include <math.h>\n#define MSV_LANES {lanes}\n" + lane_source("", ())
    source += (
        "void trig(int n, const double* x, double* s, double* c) {\n"
        "  int i, l;\n"
        "  for (i = 0; i + MSV_LANES <= n; i += MSV_LANES) {\n"
        "    msv_v v, a, b;\n"
        "    for (l = 0; l < MSV_LANES; ++l) v[l] = x[i + l];\n"
        "    msv_vsincos(v, &a, &b);\n"
        "    for (l = 0; l < MSV_LANES; ++l) { s[i + l] = a[l]; c[i + l] = b[l]; }\n"
        "  }\n}\n"
    )
    (tmp_path / "trig.c").write_text(source)
    library = tmp_path / "trig.so"
    cmd = ["cc", "-O2", *MATH_FLAGS, *flags, "-shared", "-fPIC", "-o", str(library)]
    subprocess.run([*cmd, str(tmp_path / "trig.c"), "-lm"], check=True, capture_output=True)
    rng = np.random.default_rng(3)
    tame = np.concatenate(
        [
            rng.uniform(-7.0, 7.0, 40_000),
            rng.uniform(-1e5, 1e5, 20_000),
            rng.uniform(-8e5, 8e5, 20_000),  # up to the reduction's limit
            np.arange(-400, 400) * (np.pi / 2),  # values ~1e-16 .. 1e-18: reduction error shows
            [0.0, -0.0, 1e-300, 5e-324, 1e-8, np.pi / 4, -np.pi / 4],
        ]
    )
    wild = np.array([8.1e5, -3e6, 1e300, np.inf, -np.inf, np.nan, 2.5, 7.0])
    x = np.concatenate([tame, wild])
    x = np.concatenate([x, np.zeros(-len(x) % lanes)])
    sines, cosines = np.empty_like(x), np.empty_like(x)
    pointer = ctypes.POINTER(ctypes.c_double)
    ctypes.CDLL(str(library)).trig(
        len(x), *(a.ctypes.data_as(pointer) for a in (x, sines, cosines))
    )
    with np.errstate(invalid="ignore"):
        reference_sin, reference_cos = np.sin(x), np.cos(x)
    inside = np.abs(x) <= 8e5  # lanes beside wild ones (2.5, 7.0) included
    for got, reference in ((sines, reference_sin), (cosines, reference_cos)):
        ulps = np.abs(got - reference)[inside] / np.spacing(np.abs(reference[inside]))
        assert ulps.max() <= 2.0
        np.testing.assert_array_equal(got[~inside], reference[~inside])  # libm's, NaN as NaN
