"""benchmarks/bench_tracking.py on the real simulator: both camera trackers follow a scripted push."""

from __future__ import annotations

import json

import pytest

pytestmark = pytest.mark.integration


def test_both_trackers_follow_a_scripted_push_and_are_written(load_benchmark, tmp_path):
    out = tmp_path / "tracking.json"
    bench = load_benchmark("bench_tracking")
    args = ["--suite", "push-seen", "--tasks", "1", "--steps", "6", "--noise", "0.2", "--out", str(out)]
    assert bench.main(args) == 0
    result = json.loads(out.read_text())
    assert result["noise"] == 0.2 and 0.0 <= result["visible_fraction"] <= 1.0
    assert set(result["summary"]) == {"appearance/still", "appearance/fooled", "colour/still", "colour/fooled"}
    (row,) = result["per_task"]
    assert row["object_moved_px"] > 2.0  # the scripted pusher did move the cube
    for mode, summary in result["summary"].items():
        assert len(row["errors"][mode]) == 6 and 0.0 <= summary["matched_fraction"] <= 1.0
    # a tracker that uses the camera stays nearer the cube than the map that never moves it
    assert result["summary"]["colour/still"]["mean_error_px"] < row["object_moved_px"]


def test_an_unknown_tracker_is_refused_before_anything_runs(load_benchmark, tmp_path, capsys):
    with pytest.raises(SystemExit) as info:
        load_benchmark("bench_tracking").main(["--trackers", "colour,sift", "--out", str(tmp_path / "t.json")])
    assert info.value.code == 2
    assert "--trackers: unknown sift" in capsys.readouterr().err
    assert not (tmp_path / "t.json").exists()
