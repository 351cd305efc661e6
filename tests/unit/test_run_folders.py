"""What a command leaves in its folder: the scene seed named as such in metrics.json, the log beside the
results, nothing at all when it fails before its first step; and the CLI's -q / -v and help texts."""

import json

from test_report import hand_made_episode

from vmpc.planning.episode import save_episode
from vmpc.reporting import report


def test_metrics_name_the_scene_seed_and_the_report_reads_old_records_too(tmp_path):
    save_episode(hand_made_episode(), tmp_path)  # its task's scene seed is 11
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["scene_seed"] == 11 and "seed" not in metrics  # the recipe's `seed` is the planner's
    assert "scene seed 11," in report.build_run_report(tmp_path).read_text()
    metrics["seed"] = metrics.pop("scene_seed") - 4  # a record written before the rename
    (tmp_path / "metrics.json").write_text(json.dumps(metrics))
    assert "scene seed 7," in report.build_run_report(tmp_path).read_text()
