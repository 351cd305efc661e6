"""benchmarks/bench_tracking.py on the real simulator: both camera trackers follow a scripted push."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

pytestmark = pytest.mark.integration

ROOT = Path(__file__).parents[2]


def _bench_tracking():
    spec = importlib.util.spec_from_file_location("bench_tracking", ROOT / "benchmarks" / "bench_tracking.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_both_trackers_follow_a_scripted_push_and_are_written(tmp_path):
    out = tmp_path / "tracking.json"
    assert _bench_tracking().main(["--suite", "push-seen", "--tasks", "1", "--steps", "6", "--noise", "0.2",
                                   "--out", str(out)]) == 0
    result = json.loads(out.read_text())
    assert result["noise"] == 0.2 and 0.0 <= result["visible_fraction"] <= 1.0
    assert set(result["summary"]) == {"appearance/still", "appearance/fooled", "colour/still", "colour/fooled"}
    (row,) = result["per_task"]
    assert row["object_moved_px"] > 2.0  # the scripted pusher did move the cube
    for mode, summary in result["summary"].items():
        assert len(row["errors"][mode]) == 6 and 0.0 <= summary["matched_fraction"] <= 1.0
    # a tracker that uses the camera stays nearer the cube than the map that never moves it
    assert result["summary"]["colour/still"]["mean_error_px"] < row["object_moved_px"]


def test_an_unknown_tracker_is_refused_before_anything_runs(tmp_path, capsys):
    with pytest.raises(SystemExit) as info:
        _bench_tracking().main(["--trackers", "colour,sift", "--out", str(tmp_path / "t.json")])
    assert info.value.code == 2
    assert "--trackers: unknown sift" in capsys.readouterr().err
    assert not (tmp_path / "t.json").exists()
