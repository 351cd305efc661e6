"""benchmarks/bench_reach.py on the real simulator: first candidates of a push task rolled out in MuJoCo."""

from __future__ import annotations

import json

import pytest

pytestmark = pytest.mark.integration


def test_reach_of_the_first_candidates_is_written_with_its_overrides(load_benchmark, tmp_path):
    out = tmp_path / "reach.json"
    bench = load_benchmark("bench_reach")
    assert bench.main(["--suite", "push-seen", "--tasks", "1", "--candidates", "4", "--out", str(out),
                       "--set", "sampler.initial_std_m=0.05"]) == 0
    result = json.loads(out.read_text())
    assert result["overrides"] == ["sampler.initial_std_m=0.05"] and result["candidates"] == 4
    (row,) = result["per_task"]
    assert row["task"] == "push-seen/00"
    assert row["arm_to_object_cm"] <= 15.5  # the suite starts the arm within reach of the object
    for key in ("moved_1px_fraction", "closer_2px_fraction"):
        assert row[key] * 4 == round(row[key] * 4) and 0 <= row[key] <= 1  # a share of the 4 candidates
    assert row["closer_2px_fraction"] <= row["moved_1px_fraction"]  # ending closer means it moved
    assert 0.0 < row["lifted_step_fraction"] < 1.0  # the hybrid sampler lifts in some steps, not all
    assert 0.0 <= row["best_final_px"] <= row["initial_distance_px"] + 15
