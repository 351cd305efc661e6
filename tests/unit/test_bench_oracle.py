"""benchmarks/bench_oracle.py's pure part: a plan's time against that of its roll-outs."""

import pytest


def test_each_plan_is_read_against_the_rollout_time_around_its_episode(load_benchmark):
    bench = load_benchmark("bench_oracle")
    entry = {"predictor_config": {"workers": 2},
             "episodes": [{"plan_s": [9.0, 1.0]}, {"plan_s": [4.0]}],
             "plan_predictions": [20, 20, 40], "plan_predicted_frames": [300, 300, 600],
             "rollout_ms_per_plan": [100.0, 100.0, 100.0]}
    # 20 roll-outs of 100 ms on 2 workers: 1 s; 40: 2 s. The run's first plan (worker start) is left out.
    assert bench.plan_over_rollouts(entry) == pytest.approx(1.5)  # median of 1.0 and 2.0
    entry["rollout_ms_per_plan"] = [100.0, 50.0, 200.0]  # the host sped up, then slowed down
    assert bench.plan_over_rollouts(entry) == pytest.approx((2.0 + 1.0) / 2)
    entry["predictor_config"], entry["plan_predictions"] = {"workers": 4}, [20, 1, 40]  # one candidate: in process
    entry["plan_predicted_frames"] = [300, 15, 600]
    assert bench.plan_over_rollouts(entry) == pytest.approx((1.0 / 0.05 + 4.0 / 2.0) / 2)


def test_a_shorter_plan_is_read_against_its_own_frames(load_benchmark):
    bench = load_benchmark("bench_oracle")
    entry = {"predictor_config": {"workers": 2}, "episodes": [{"plan_s": [9.0, 0.4, 0.2]}],
             "plan_predictions": [20, 20, 20], "plan_predicted_frames": [300, 120, 60],
             "rollout_ms_per_plan": [100.0, 100.0, 100.0]}
    # 20 roll-outs of 6 and 3 of the 15 timed steps (100 ms) on 2 workers: 0.4 and 0.2 s
    assert bench.plan_over_rollouts(entry) == pytest.approx(1.0)
