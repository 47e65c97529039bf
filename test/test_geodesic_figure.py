"""The geodesic-figure experiment: outputs, MSV <= Riemannian, and draw_configuration's placement."""

import csv

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from msv_planner.experiments import geodesic_figure  # noqa: E402
from msv_planner.systems import load_system  # noqa: E402


def test_main_writes_png_and_csv_with_msv_below_riemannian(tmp_path, capsys):
    assert geodesic_figure.main(["--out", str(tmp_path), "--steps", "8"]) == 0
    png = tmp_path / "geodesics.png"
    assert png.stat().st_size > 10_000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with open(tmp_path / "geodesics.csv", newline="") as stream:
        rows = list(csv.DictReader(stream))
    assert tuple(rows[0]) == geodesic_figure.COLUMNS
    volumes = {(r["system"], r["pair"], r["metric"]): float(r["swept_volume"]) for r in rows}
    pairs = {(p.system, p.label) for p in geodesic_figure.FIGURE_PAIRS}
    assert len(rows) == 2 * len(pairs) == 2 * len(geodesic_figure.FIGURE_PAIRS)
    assert {r["system"] for r in rows} == {
        "rod",
        "arrowhead",
        "bracket",
        "double_pendulum",
        "triple_pendulum",
    }
    for system, pair in pairs:
        msv, riemannian = volumes[system, pair, "msv"], volumes[system, pair, "riemannian"]
        assert 0 < msv <= riemannian * (1 + 1e-9), (system, pair, msv, riemannian)
    assert all(float(r["solve_time_s"]) >= 0 for r in rows)
    assert "triple_pendulum" in capsys.readouterr().out


def test_draw_configuration_places_a_rod():
    fig, ax = plt.subplots()
    (patch,) = geodesic_figure.draw_configuration(
        ax, load_system("rod"), [1.0, 2.0, np.pi / 2], facecolor="red"
    )
    # the 1 x 0.1 rod turned a quarter turn about its centre, then moved to (1, 2)
    expected = [(1.05, 1.5), (1.05, 2.5), (0.95, 2.5), (0.95, 1.5)]
    np.testing.assert_allclose(patch.get_xy()[:4], expected, atol=1e-12)
    assert patch in ax.patches
    plt.close(fig)


def test_draw_configuration_places_arm_links_by_forward_kinematics():
    fig, ax = plt.subplots()
    patches = geodesic_figure.draw_configuration(ax, load_system("double_pendulum"), [np.pi / 2, 0])
    assert len(patches) == 2
    # both unit links stand along +y: link 1 spans y in [0, 1], link 2 y in [1, 2], |x| <= 0.05
    for patch, (low, high) in zip(patches, [(0.0, 1.0), (1.0, 2.0)]):
        xy = patch.get_xy()
        np.testing.assert_allclose([xy[:, 1].min(), xy[:, 1].max()], [low, high], atol=1e-12)
        np.testing.assert_allclose(np.abs(xy[:, 0]).max(), 0.05, atol=1e-12)
    plt.close(fig)


def test_draw_configuration_rejects_3d_systems():
    fig, ax = plt.subplots()
    with pytest.raises(ValueError, match="not planar"):
        geodesic_figure.draw_configuration(ax, load_system("rod3d"), [0, 0, 0, 0, 0, 0, 1])
    plt.close(fig)


def test_snapshot_indices_keep_start_and_goal():
    np.testing.assert_array_equal(geodesic_figure.snapshot_indices(21, 11), np.arange(0, 21, 2))
    indices = geodesic_figure.snapshot_indices(9, 10)
    assert indices[0] == 0 and indices[-1] == 8
