"""`vmpc compare`: benchmark folders merged, shares of the reference's improvement and ratios to the baseline's
final distance over the tasks two methods share, and one-line errors for folders that do not fit together."""

import json

import pytest

from vmpc.cli import main
from vmpc.mpc import TIMING_KEYS, episode_metrics


def write_method(folder, method, finals, suite="push-seen", start=10.0, first=0):
    """Episode records as `vmpc bench` writes them: task i starts `start` px from its goal, ends finals[i]."""
    out = folder / "episodes" / method
    out.mkdir(parents=True, exist_ok=True)
    for i, final in enumerate(finals, start=first):
        metrics = episode_metrics([[0, 0]], [[0, start]], [[0, start - final]])
        record = {"task": f"{suite}/{i:02d}", "index": i, "metrics": metrics, "steps": 3,
                  "timing": dict.fromkeys(TIMING_KEYS, 0.1)}
        (out / f"{i:03d}.json").write_text(json.dumps(record))


def run(capsys, *argv):
    code = main(["compare", *map(str, argv)])
    captured = capsys.readouterr()
    return code, captured.out, captured.err.strip()


def test_shares_and_ratios_are_taken_over_the_common_tasks(tmp_path, capsys):
    refs, oracle, model = tmp_path / "refs", tmp_path / "oracle", tmp_path / "model"
    write_method(refs, "random", [10.0, 10.0, 10.0, 8.0])          # improvements 0, 0, 0, 2
    write_method(oracle, "oracle-expdist", [0.0, 2.0])             # tasks 0-1 only: improvements 10, 8
    write_method(model, "sna", [5.0, 5.0, 1.0, 1.0])               # improvements 5, 5, 9, 9
    code, out, _ = run(capsys, refs, oracle, model, "--out", tmp_path / "cmp")
    assert code == 0
    result = json.loads((tmp_path / "cmp" / "compare.json").read_text())
    sna = result["methods"]["sna"]
    assert sna["share"] == {"value": pytest.approx(10 / 18), "tasks": 2}       # (5 + 5) / (10 + 8)
    assert sna["final_ratio"] == {"value": pytest.approx(3 / 9.5), "tasks": 4}  # mean 3 / mean 9.5
    assert sna["final_distance_px"]["mean"] == pytest.approx(3.0) and sna["tasks"] == [0, 1, 2, 3]
    assert result["methods"]["random"]["share"] == {"value": pytest.approx(0.0), "tasks": 2}
    assert "| sna | 4 | 3.00 ± 2.00 | 7.00 ± 2.00 | – | 55.6 % (2) | 0.32 (4) |" in out
    assert (tmp_path / "cmp" / "compare.md").read_text() in out
    assert (tmp_path / "cmp" / "compare.png").stat().st_size > 1000


def test_without_the_default_reference_there_is_no_share_column(tmp_path, capsys):
    write_method(tmp_path / "a", "sna", [5.0])
    write_method(tmp_path / "b", "expert", [2.0])
    code, out, _ = run(capsys, tmp_path / "a", tmp_path / "b")
    assert code == 0 and "share" not in out and "random" not in out
    code, out, _ = run(capsys, tmp_path / "a", tmp_path / "b", "--reference", "expert")
    assert code == 0 and "| sna | 1 | 5.00 ± 0.00 | 5.00 ± 0.00 | – | 62.5 % (1) |" in out


@pytest.mark.parametrize("case", ["clash", "suite", "corrupt", "empty", "reference"])
def test_folders_that_do_not_fit_together_give_one_line_naming_the_place(tmp_path, capsys, case):
    a, b = tmp_path / "a", tmp_path / "b"
    write_method(a, "sna", [5.0, 4.0])
    argv = [a, b]
    if case == "clash":
        write_method(b, "sna", [3.0])
        expected = f"{b}: method 'sna' is also in {a}"
    elif case == "suite":
        write_method(b, "expert", [3.0], suite="push-unseen")
        expected = f"{b}: episodes/expert holds suite 'push-unseen', the others 'push-seen'"
    elif case == "corrupt":
        write_method(b, "expert", [3.0])
        (b / "episodes" / "expert" / "000.json").write_text('{"task": "push-seen/00", "index": 0')
        expected = f"{b / 'episodes' / 'expert' / '000.json'}: not an episode record"
    elif case == "empty":
        b.mkdir()
        expected = f"{b}: not a benchmark folder (no episodes/"
    else:
        write_method(b, "expert", [3.0])
        argv += ["--reference", "oracle"]
        expected = "--reference: no method 'oracle' in"
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert err.startswith(f"vmpc: error: {expected}") and "\n" not in err, err
