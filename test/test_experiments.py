"""Experiments: the triangle-inequality run fans out on a local Dask cluster and resumes."""

import pytest

from msv_planner.experiments import triangle
from msv_planner.experiments.fanout import read_rows


@pytest.mark.slow  # 10-30 s here: a Dask cluster of two workers
def test_triangle_experiment_runs_on_two_workers_and_resumes(tmp_path):
    args = ["--out", str(tmp_path), "--systems", "rod", "--steps", "6", "--chunk", "2"]
    triangle.main([*args, "--triplets", "4", "--workers", "2"])
    first = read_rows(tmp_path / "triplets.csv")
    assert sorted(int(r["index"]) for r in first) == [0, 1, 2, 3]
    for row in first:
        d_ab, d_bc, d_ac = (float(row[k]) for k in ("d_ab", "d_bc", "d_ac"))
        assert int(row["holds"]) == int(d_ac <= (d_ab + d_bc) * (1 + triangle.TOLERANCE))
    triangle.main([*args, "--triplets", "6", "--workers", "2"])
    rows = read_rows(tmp_path / "triplets.csv")
    assert sorted(int(r["index"]) for r in rows) == [0, 1, 2, 3, 4, 5]  # resumed: no repeats
    assert rows[:4] == first
    (rate,) = read_rows(tmp_path / "rates.csv")
    assert rate["system"] == "rod" and int(rate["triplets"]) == 6
    assert (tmp_path / "rates.png").stat().st_size > 1000


def test_triplets_are_reproducible():
    from msv_planner.systems import load_system

    system = load_system("double_pendulum")
    first, again = triangle.triplet(system, 0, 17), triangle.triplet(system, 0, 17)
    assert all((x == y).all() for x, y in zip(first, again))
    assert not (triangle.triplet(system, 0, 18)[0] == first[0]).all()


def test_pool_triplets_check_all_three_sides():
    # Points on a line at 0, 1, 3 and one distance made too long: d(0, 2) = 5 > 1 + 2.
    rows = [
        {"i": "0", "j": "1", "distance": "1"},
        {"i": "1", "j": "2", "distance": "2"},
        {"i": "0", "j": "2", "distance": "3"},
        {"i": "0", "j": "3", "distance": "1"},
        {"i": "1", "j": "3", "distance": "1"},
        {"i": "2", "j": "3", "distance": "2.5"},
    ]
    assert triangle.pool_triplets(rows, 4) == (4, 4, [])
    rows[2]["distance"] = "5"  # now (0, 1, 2) fails on its longest side, (0, 2, 3) on 5 > 1 + 2.5
    assert triangle.pool_triplets(rows, 4) == (4, 2, [(0, 1, 2), (0, 2, 3)])
    assert triangle.pool_triplets(rows[:3], 4) == (1, 0, [(0, 1, 2)])  # incomplete triplets skipped


def test_pool_run_solves_each_pair_once_and_resumes(tmp_path):
    args = ["--out", str(tmp_path), "--systems", "rod", "--steps", "6", "--workers", "1"]
    triangle.main([*args, "--pool", "3"])
    assert len(read_rows(tmp_path / "pairs.csv")) == 3
    triangle.main([*args, "--pool", "4"])  # grows the pool: only the 3 new pairs are solved
    pairs = read_rows(tmp_path / "pairs.csv")
    assert sorted((int(r["i"]), int(r["j"])) for r in pairs) == [
        (0, 1),
        (0, 2),
        (0, 3),
        (1, 2),
        (1, 3),
        (2, 3),
    ]
    (rate,) = read_rows(tmp_path / "pool_rates.csv")
    assert int(rate["triplets"]) == 4 and float(rate["rate_percent"]) == 100.0
    with pytest.raises(SystemExit, match="made with"):  # another seed would mix two pools
        triangle.main([*args, "--pool", "4", "--seed", "1"])


def test_the_trajectory_table_blends_a_curved_arm_plan(capsys):
    from msv_planner.experiments import trajectory_figure

    assert trajectory_figure.main(["--table", "arm_tight"]) == 0
    row = capsys.readouterr().out.strip().splitlines()[-1].split(", ")
    name, rows, exact, blended, rests, deviation = row
    assert name == "arm_tight" and int(rows) > 2
    assert float(blended) < float(exact) and int(rests) < int(rows)
    assert 0 < float(deviation) <= 0.05 + 1e-9


def test_a_run_refuses_to_resume_results_made_with_other_settings(tmp_path):
    """``--polish`` (or another M, family, ...) on an output folder of another run is refused
    before anything is solved: its rows would silently mix two experiments."""
    args = ["--out", str(tmp_path), "--systems", "rod", "--triplets", "2", "--workers", "1"]
    triangle.check_settings(tmp_path, {"polish": False}, "run.json", "triplets.csv")
    with pytest.raises(SystemExit, match="made with"):
        triangle.main([*args, "--polish"])
    (tmp_path / "run.json").unlink()
    (tmp_path / "triplets.csv").write_text("system,index\n")
    with pytest.raises(SystemExit, match="settings unknown"):
        triangle.main(args)
    pool = tmp_path / "pool"
    pool.mkdir()
    (pool / "pairs.csv").write_text("system,i,j\n")
    with pytest.raises(SystemExit, match="settings unknown"):
        triangle.main([*args, "--pool", "3", "--out", str(pool)])
