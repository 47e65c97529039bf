"""bench_optimal's --merge: result folders of split runs concatenated, summarised, plotted."""

from __future__ import annotations

import csv
import math

from msv_planner.experiments import bench_optimal
from msv_planner.experiments.fanout import write_rows


def _run(scene, planner, seed, swept, valid):
    return {
        "scene": scene,
        "planner": planner,
        "seed": seed,
        "time_s": 40.0,
        "swept_volume": swept,
        "floor": 1.0,
        "valid_5mm": valid,
        "above_floor": "" if valid == "" else True,
        "cpu_s": 12.0,
    }


def test_merge_concatenates_split_folders_and_summarises(tmp_path):
    star, connect = "msv rrt_star", "ompl RRTConnect + simplify"
    a, b, out = tmp_path / "a", tmp_path / "b", tmp_path / "out"
    write_rows(
        a / "runs.csv",
        [_run("arm_tight", star, s, v, True) for s, v in enumerate([3.0, 5.0, 4.0])]
        + [_run("arm_tight", connect, 0, math.nan, "")],
    )
    curve = {"scene": "arm_tight", "planner": star, "seed": 0, "t": 5.0, "swept": 3.0}
    write_rows(a / "curves.csv", [curve])
    write_rows(b / "runs.csv", [_run("crossroad", star, 0, 2.0, False)])  # no curves.csv
    bench_optimal.main(["--merge", str(a), str(b), "--out", str(out), "--time-limit", "40"])

    rows, curves = bench_optimal.merge_results([a, b])
    assert len(rows) == 5 and len(curves) == 1
    assert rows[0]["seed"] == 0 and rows[0]["swept_volume"] == 3.0 and rows[0]["cpu_s"] == 12.0
    assert math.isnan(rows[3]["swept_volume"])
    with (out / "summary.csv").open(newline="") as handle:
        summary = {(r["scene"], r["planner"]): r for r in csv.DictReader(handle)}
    assert float(summary["arm_tight", star]["median_swept_volume"]) == 4.0
    assert summary["arm_tight", star]["solved"] == "3/3"
    assert summary["arm_tight", star]["valid_5mm"] == "3"
    assert summary["arm_tight", connect]["solved"] == "0/1"
    assert float(summary["arm_tight", connect]["median_swept_volume"]) == math.inf
    assert summary["crossroad", star]["valid_5mm"] == "0"
    assert (out / "anytime.png").exists()
    with (out / "runs.csv").open(newline="") as handle:
        assert len(list(csv.DictReader(handle))) == 5
