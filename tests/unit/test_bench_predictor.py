"""benchmarks/bench_predictor.py on a tiny run: the precisions it times (float32 alone unless asked or the CPU
has native bf16) and a one-line usage error for a precision it does not know."""

import json

import pytest


def test_float32_alone_times_planning_and_writes_what_it_timed(tmp_path, load_benchmark, capsys):
    bench = load_benchmark("bench_predictor")
    bench.default_variant = lambda: "none+compile"  # what the planner runs on a CPU without native bf16
    out = tmp_path / "predictor.json"
    code = bench.main(["--quick", "--sizes", "compact", "--no-training", "--precisions", "none",
                       "--out", str(out)])
    assert code == 0
    result = json.loads(out.read_text())
    assert result["precisions"] == ["none"]
    compact = result["configs"]["compact"]
    assert set(compact["planning"]) == {"none", "none+compile"}
    assert "bf16_vs_fp32_max_abs_diff" not in compact and compact["mpc_step_target_s"] == 3.0
    assert compact["planning"]["none"]["mpc_step_s"] > 0
    assert result["matmul_2048_gflops"].keys() == {"float32"}  # no emulated bf16 matmul timed either
    assert "bf16" not in capsys.readouterr().out


def test_the_default_is_bf16_only_where_it_is_native(load_benchmark, monkeypatch):
    bench = load_benchmark("bench_predictor")
    monkeypatch.setattr(bench.compiled_module, "fast_bf16", lambda device: False)
    assert bench.default_precisions() == ["none"]
    monkeypatch.setattr(bench.compiled_module, "fast_bf16", lambda device: True)
    assert bench.default_precisions() == ["none", "bf16"]


def test_an_unknown_precision_is_a_usage_error(load_benchmark, capsys):
    bench = load_benchmark("bench_predictor")
    with pytest.raises(SystemExit) as info:
        bench.main(["--precisions", "fp16"])
    assert info.value.code == 2 and "--precisions: expected none and/or bf16" in capsys.readouterr().err
    with pytest.raises(SystemExit) as info:  # each once: a repeat would time it twice
        bench.main(["--precisions", "none,none"])
    assert info.value.code == 2 and "each once" in capsys.readouterr().err
    bench.default_variant = lambda: "none+compile"  # before anything is timed: leaving out what the planner runs
    with pytest.raises(SystemExit) as info:
        bench.main(["--precisions", "bf16"])
    assert info.value.code == 2 and "leaves out none+compile" in capsys.readouterr().err
