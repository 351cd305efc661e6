"""benchmarks/bench_layers.py on a tiny run of the shipped SNA: every convolution timed at the batch asked
for, the roll-out beside them, and a one-line usage error for a checkpoint that is not there."""

import json

import pytest


def test_every_convolution_is_timed_beside_the_rollout(tmp_path, load_benchmark):
    bench = load_benchmark("bench_layers")
    out = tmp_path / "layers.json"
    code = bench.main(["--batch", "8", "--repeats", "1", "--timings", "1", "--threads", "1", "--out", str(out)])
    assert code == 0
    result = json.loads(out.read_text())
    (round_,) = result["rounds"]
    layers = round_["layers"]
    assert {"head", "trunk.stem.1", "trunk.up.0", "trunk.cells.0.gates"} <= set(layers)
    assert all(entry["input"][0] == 8 and entry["gflop"] > 0 and entry["ms"] > 0 for entry in layers.values())
    # the SNA's FLOPs are its convolutions': the layers' sum is one predicted step's work at batch 8
    step_gflop = result["model_gflop_per_rollout"] / result["horizon"]
    assert sum(entry["gflop"] for entry in layers.values()) == pytest.approx(step_gflop, rel=0.01)
    assert 0 < round_["convolutions_share_of_rollout"] and 0 < round_["model_fraction_of_matmul"]
    assert 0 < round_["model_fraction_of_onednn_gemm"] and all(r > 0 for r in round_["float32_onednn_gemm_gflops"])
    assert round_["rollout_s_compositing_with_torch"] > 0 and round_["one_pass_compositing_time_ratio"] > 0


def test_a_missing_checkpoint_is_a_usage_error(tmp_path, load_benchmark, capsys):
    bench = load_benchmark("bench_layers")
    with pytest.raises(SystemExit) as info:
        bench.main(["--checkpoint", str(tmp_path / "none.pt"), "--out", str(tmp_path / "layers.json")])
    assert info.value.code == 2 and "none.pt" in capsys.readouterr().err
    assert not (tmp_path / "layers.json").exists()
    with pytest.raises(SystemExit) as info:
        bench.main(["--batch", "0"])
    assert info.value.code == 2
