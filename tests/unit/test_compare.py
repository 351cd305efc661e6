"""`vmpc compare`: benchmark folders merged, shares of the reference's improvement (with bootstrap intervals)
and ratios to the baseline's final distance over the tasks two methods share, seeds pooled into groups, paired
differences, and one-line errors for folders and options that do not fit together."""

import json

import pytest

from vmpc.cli.main import main
from vmpc.planning.episode import TIMING_KEYS, episode_metrics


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
    assert sna["share"]["value"] == pytest.approx(10 / 18) and sna["share"]["tasks"] == 2  # (5 + 5) / (10 + 8)
    low, high = sna["share"]["ci95"]  # two tasks resampled: between 5/10 (task 0 twice) and 5/8 (task 1 twice)
    assert 0.5 <= low < 10 / 18 < high <= 5 / 8
    assert sna["final_ratio"] == {"value": pytest.approx(3 / 9.5), "tasks": 4}  # mean 3 / mean 9.5
    assert sna["final_distance_px"]["mean"] == pytest.approx(3.0) and sna["tasks"] == [0, 1, 2, 3]
    assert result["methods"]["random"]["share"]["value"] == pytest.approx(0.0)
    share = f"55.6 % [{100 * low:.1f}, {100 * high:.1f}] (2)"
    assert f"| sna | 4 | 50 % [15, 85] (2/4) | 3.00 ± 2.00 | 7.00 ± 2.00 | – | {share} | 0.32 (4) |" in out
    assert (tmp_path / "cmp" / "compare.md").read_text() in out
    assert (tmp_path / "cmp" / "compare.png").stat().st_size > 1000


def test_without_the_default_reference_there_is_no_share_column(tmp_path, capsys):
    write_method(tmp_path / "a", "sna", [5.0])
    write_method(tmp_path / "b", "expert", [2.0])
    code, out, _ = run(capsys, tmp_path / "a", tmp_path / "b")
    assert code == 0 and "share" not in out and "random" not in out
    code, out, _ = run(capsys, tmp_path / "a", tmp_path / "b", "--reference", "expert")
    assert code == 0  # no share interval from one task
    assert "| sna | 1 | 0 % [0, 79] (0/1) | 5.00 ± 0.00 | 5.00 ± 0.00 | – | 62.5 % (1) |" in out


def test_a_share_that_is_the_same_on_every_task_has_no_spread(tmp_path, capsys):
    write_method(tmp_path / "o", "oracle-expdist", [0.0, 2.0, 4.0, 6.0])  # improvements 10, 8, 6, 4
    write_method(tmp_path / "m", "half", [5.0, 6.0, 7.0, 8.0])            # improvements 5, 4, 3, 2
    write_method(tmp_path / "m", "uneven", [0.0, 10.0, 0.0, 10.0])        # improvements 10, 0, 10, 0
    code, _, _ = run(capsys, tmp_path / "o", tmp_path / "m", "--out", tmp_path / "cmp")
    assert code == 0
    methods = json.loads((tmp_path / "cmp" / "compare.json").read_text())["methods"]
    assert methods["half"]["share"]["ci95"] == pytest.approx([0.5, 0.5])
    low, high = methods["uneven"]["share"]["ci95"]  # 20 / 28 over the four tasks; 0 to 10/6 per task
    assert 0.0 <= low < 20 / 28 < high <= 10 / 6 and high - low > 0.5


def test_resamples_whose_reference_improved_by_nothing_give_no_interval():
    """A resample whose reference improvements sum to zero has no ratio: no interval, rather than an
    infinite end."""
    import numpy as np

    from vmpc.evaluation.compare import _share_cell, bootstrap_ratio

    low, high = bootstrap_ratio(np.array([1.0, 1.0]), np.array([1.0, -1.0]))
    assert np.isnan(low) and np.isnan(high)
    assert _share_cell({"value": 0.5, "tasks": 2, "ci95": [0.2, float("inf")]}) == "50.0 % (2)"


def test_seeds_pool_into_a_group_and_rows_pair_against_one(tmp_path, capsys):
    write_method(tmp_path / "o", "oracle-expdist", [0.0, 0.0, 0.0])      # improvements 10, 10, 10
    write_method(tmp_path / "s0", "sna", [4.0, 6.0, 8.0])
    write_method(tmp_path / "s1", "sna-s100", [6.0, 6.0])                  # tasks 0-1 only
    write_method(tmp_path / "d", "dna", [4.0, 5.0, 5.0])
    code, out, _ = run(capsys, tmp_path / "o", tmp_path / "s0", tmp_path / "s1", tmp_path / "d",
                       "--group", "sna-both=sna,sna-s100", "--against", "sna-both", "--out", tmp_path / "cmp")
    assert code == 0
    methods = json.loads((tmp_path / "cmp" / "compare.json").read_text())["methods"]
    both = methods["sna-both"]
    assert both["members"] == ["sna", "sna-s100"] and both["episodes"] == 4 and both["tasks"] == [0, 1]
    assert both["share"]["value"] == pytest.approx((5 + 4) / 20)            # per task (6+4)/2, (4+4)/2 over 10+10
    assert both["share"]["members"] == pytest.approx([(6 + 4) / 20, (4 + 4) / 20])  # on the group's tasks
    assert both["final_distance_px"]["mean"] == pytest.approx((4 + 6 + 6 + 6) / 4)  # task 2 left out
    assert "paired" not in both
    assert methods["dna"]["paired"] == {"mean": pytest.approx(-1.0), "se": pytest.approx(0.0),
                                        "closer": 2, "tasks": 2}            # 4 - (4+6)/2, 5 - (6+6)/2
    assert methods["sna"]["paired"]["closer"] == 1 and methods["sna"]["paired"]["tasks"] == 2
    assert "(2; members 50.0, 40.0)" in out and "final − sna-both's (px)" in out
    assert "| sna-both | 2 |" in out  # tasks, not the 4 pooled episodes
    assert "-1.00 ± 0.00 (closer on 2 of 2)" in out


def test_a_method_run_over_two_folders_is_one_method(tmp_path, capsys):
    a, b = tmp_path / "a", tmp_path / "b"  # tasks 0-1 and tasks 2-3 of one bench, run apart (bench.first)
    write_method(a, "sna", [5.0, 4.0])
    write_method(a, "random", [10.0, 9.0])
    write_method(b, "sna", [2.0, 3.0], first=2)
    write_method(b, "random", [10.0, 10.0], first=2)
    code, out, err = run(capsys, a, b, "--reference", "sna", "--out", tmp_path / "cmp")
    assert code == 0, err
    methods = json.loads((tmp_path / "cmp" / "compare.json").read_text())["methods"]
    assert methods["sna"]["episodes"] == 4 and methods["random"]["episodes"] == 4
    assert methods["sna"]["final_distance_px"]["mean"] == pytest.approx(3.5)


@pytest.mark.parametrize("case", ["clash", "suite", "corrupt", "empty", "reference", "member", "taken",
                                  "against", "twice", "disjoint"])
def test_folders_that_do_not_fit_together_give_one_line_naming_the_place(tmp_path, capsys, case):
    a, b = tmp_path / "a", tmp_path / "b"
    write_method(a, "sna", [5.0, 4.0])
    argv = [a] if case in ("member", "taken", "against", "twice", "disjoint") else [a, b]
    if case == "clash":
        write_method(b, "sna", [3.0], first=1)
        expected = f"{b}: method 'sna' task 1 is also in {a} (each task of a method once)"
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
    elif case == "reference":
        write_method(b, "expert", [3.0])
        argv += ["--reference", "oracle"]
        expected = "--reference: no method or group 'oracle' in"
    elif case == "member":
        argv += ["--group", "both=sna,sna-s100"]
        expected = "--group both=sna,sna-s100: no method 'sna-s100' (methods: sna)"
    elif case == "taken":
        argv += ["--group", "sna=sna"]
        expected = "--group sna=sna: the name 'sna' is already a method or group"
    elif case == "twice":
        argv += ["--group", "both=sna,sna"]
        expected = "--group both=sna,sna: a method listed twice"
    elif case == "disjoint":
        write_method(a, "dna", [3.0], first=5)  # task 5 only: no task in common with sna's 0-1
        argv += ["--group", "both=sna,dna"]
        expected = "--group both=sna,dna: its methods share no task"
    else:
        argv += ["--group", "pooled=sna", "--against", "dna"]
        expected = "--against: no method or group 'dna' in"
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert err.startswith(f"vmpc: error: {expected}") and "\n" not in err, err
    if case == "against":  # the names it could have been
        assert err.rstrip().endswith("(methods: sna; groups: pooled)"), err
