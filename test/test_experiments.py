"""Experiments: the triangle-inequality run fans out on a local Dask cluster and resumes."""

from msv_planner.experiments import triangle
from msv_planner.experiments.fanout import read_rows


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
