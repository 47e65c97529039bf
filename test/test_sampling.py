"""Sampling by the metric's volume (Busemann-Hausdorff): the density it claims, and uniform where
the metric is left-invariant."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from msv_planner.planning import load_scene, planning_metric
from msv_planner.planning.sampling import MetricVolumeSampler, make_sampler
from msv_planner.planning.space import MotionSpace
from msv_planner.systems import load_system

SAMPLES = 30_000
BINS = 12


@pytest.fixture(scope="module")
def pendulum():
    system = load_system("double_pendulum")
    metric = planning_metric(system, "msv")
    lower, upper = np.full(2, -np.pi), np.full(2, np.pi)
    return system, MetricVolumeSampler(system, metric, lower, upper)


def test_the_pendulum_density_depends_on_the_elbow_alone(pendulum):
    system, sampler = pendulum
    elbow = np.linspace(-np.pi, np.pi, 9)
    for shoulder in (-2.0, 0.0, 1.3):
        q = np.column_stack([np.full_like(elbow, shoulder), elbow])
        assert np.allclose(sampler.density(q), sampler.density(np.c_[np.zeros(9), elbow]))
    density = sampler.density(np.c_[np.zeros(9), elbow])
    assert not sampler.constant
    assert density.max() / density.min() > 1.1  # straight/folded vs elbow at a right angle
    assert np.argmin(density) in (2, 6)  # +-pi/2


def test_samples_follow_the_density(pendulum):
    """Chi-square on both 1-D marginals (fixed seed): the elbow follows the density, integrated
    per bin on a fine grid; the shoulder is uniform; and the elbow is *not* uniform (power)."""
    system, sampler = pendulum
    rng = np.random.default_rng(7)
    q = np.array([sampler(rng) for _ in range(SAMPLES)])
    assert sampler.exceeded == 0 and sampler.accepted >= SAMPLES
    edges = np.linspace(-np.pi, np.pi, BINS + 1)
    grid = np.linspace(-np.pi, np.pi, BINS * 64, endpoint=False) + np.pi / (BINS * 64)
    density = sampler.density(np.c_[np.zeros_like(grid), grid])
    expected = density.reshape(BINS, 64).sum(axis=1)
    expected = SAMPLES * expected / expected.sum()
    elbow, _ = np.histogram(q[:, 1], edges)
    assert stats.chisquare(elbow, expected).pvalue > 0.01
    assert stats.chisquare(elbow).pvalue < 1e-3  # uniform is rejected: the test has power
    shoulder, _ = np.histogram(q[:, 0], edges)
    assert stats.chisquare(shoulder).pvalue > 0.01
    assert stats.kstest(q[:, 0], stats.uniform(-np.pi, 2 * np.pi).cdf).pvalue > 0.01


@pytest.mark.parametrize("name", ["rod", "arrowhead"])
def test_free_bodies_have_a_constant_density_so_sampling_is_uniform(name):
    system = load_system(name)
    lower, upper = np.array([-4.0, -3.0, -np.pi]), np.array([4.0, 3.0, np.pi])
    sampler = MetricVolumeSampler(system, planning_metric(system, "msv"), lower, upper)
    assert sampler.constant  # F(q, v) = G_B(v): left-invariant
    rng, reference = np.random.default_rng(3), np.random.default_rng(3)
    for _ in range(20):
        assert np.array_equal(sampler(rng), system.random_configuration(reference, lower, upper))


def test_the_riemannian_chart_metric_gives_uniform_sampling():
    system = load_system("double_pendulum")
    lower, upper = np.full(2, -np.pi), np.full(2, np.pi)
    sampler = MetricVolumeSampler(system, planning_metric(system, "riemannian"), lower, upper, 50)
    assert sampler.constant


def test_motion_space_dispatches_on_its_sampler():
    scene = load_scene("arm_tight")
    metric = planning_metric(scene.system, "riemannian")  # no table needed
    uniform = scene.space(metric)
    assert uniform.sampler == "uniform"
    rng, reference = np.random.default_rng(0), np.random.default_rng(0)
    assert np.array_equal(
        uniform.sample(rng), scene.system.random_configuration(reference, *scene.sampling_box())
    )
    weighted = scene.space(metric, sampler="metric_volume")
    q = np.array([weighted.sample(rng) for _ in range(50)])
    lower, upper = scene.sampling_box()
    assert np.all(q >= lower) and np.all(q <= upper)


def test_bad_arguments_are_refused():
    system = load_system("double_pendulum")
    metric = planning_metric(system, "riemannian")
    box = (np.full(2, -np.pi), np.full(2, np.pi))
    with pytest.raises(ValueError, match="unknown sampler 'gaussian'"):
        MotionSpace(system, metric, *box, sampler="gaussian")
    with pytest.raises(ValueError, match="unknown sampler"):
        make_sampler("gaussian", system, metric, *box)
    with pytest.raises(ValueError, match="pilot"):
        MetricVolumeSampler(system, metric, *box, pilot=1)
    with pytest.raises(ValueError, match="safety"):
        MetricVolumeSampler(system, metric, *box, safety=0.5)


def test_the_sampler_comparison_plans_free_bodies_once_and_tests_arms(tmp_path, capsys):
    import csv

    from msv_planner.experiments import samplers

    out = tmp_path / "samplers.csv"
    samplers.main(["--seeds", "2", "--scenes", "arm_tight", "--widths", "1.0", "--out", str(out)])
    with open(out) as f:
        rows = {(r["problem"], r["sampler"]): r for r in csv.DictReader(f)}
    assert set(rows) == {
        (p, s) for p in ("arm_tight", "narrow_passage w=1.0") for s in samplers.SAMPLER_NAMES
    }
    free = rows["narrow_passage w=1.0", "uniform"], rows["narrow_passage w=1.0", "metric_volume"]
    assert free[1]["note"] == "same draws" and free[0]["nodes"] == free[1]["nodes"]
    assert rows["arm_tight", "metric_volume"]["note"].startswith("Mann-Whitney p = ")
    assert all(float(r["success"]) == 1.0 for r in rows.values())
    assert "same draws" in capsys.readouterr().out
