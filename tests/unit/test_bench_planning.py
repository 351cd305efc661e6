"""benchmarks/bench_planning.py's pure parts: variant strings and lists, a plan's seconds from an episode's timing."""

from types import SimpleNamespace

import pytest


def test_a_variant_string_keeps_commas_inside_a_section(load_benchmark):
    bench = load_benchmark("bench_planning")
    name, recipe, overrides = bench.parse_variant(
        "cem=recipes/sna_expdist.yaml,predictor.compile=false,optimizer={type: cem, samples: 200},mpc.steps=[3]")
    assert (name, recipe) == ("cem", "recipes/sna_expdist.yaml")
    assert overrides == ["predictor.compile=false", "optimizer={type: cem, samples: 200}", "mpc.steps=[3]"]
    assert bench.parse_variant("plain=recipes/x.yaml") == ("plain", "recipes/x.yaml", [])


def test_bench_variants_plan_without_frames_and_names_must_differ(load_benchmark):
    bench = load_benchmark("bench_planning")
    variants = bench.variant_list(["a=recipes/x.yaml,mpc.steps=3"], ["b=recipes/x.yaml"])
    assert variants == [("a", "recipes/x.yaml", ["mpc.steps=3"], True), ("b", "recipes/x.yaml", [], False)]
    assert [v[0] for v in bench.variant_list(None, [])] == [bench.parse_variant(v)[0] for v in bench.DEFAULT_VARIANTS]
    assert bench.variant_list(None, ["b=recipes/x.yaml"]) == [("b", "recipes/x.yaml", [], False)]
    with pytest.raises(ValueError, match="must differ"):
        bench.variant_list(["a=recipes/x.yaml"], ["a=recipes/y.yaml"])


def test_a_plan_is_charged_the_planning_seconds_of_the_steps_it_executed(load_benchmark):
    bench = load_benchmark("bench_planning")
    step = {"predictor_s": 0.5, "cost_s": 0.1, "optimizer_s": 0.1, "env_s": 9.0}  # env time is not planning
    plans = [SimpleNamespace(step=s) for s in (0, 3, 6)]
    episode = SimpleNamespace(plans=plans, timing=[step] * 7)  # the last plan ran one step (the episode ended)
    assert bench.plan_seconds(episode) == pytest.approx([2.1, 2.1, 0.7])
    assert bench.plan_seconds(episode, ("predictor_s",)) == pytest.approx([1.5, 1.5, 0.5])


def test_the_models_rate_leaves_out_the_runs_first_plan(load_benchmark):
    bench = load_benchmark("bench_planning")
    # the first plan compiled for 40 s: the rate is that of the two after it
    assert bench.model_rate([10.0, 10.0, 5.0], [40.0, 0.5, 0.25]) == pytest.approx(15.0 / 0.75)


def test_the_matmul_fraction_weighs_each_plan_by_the_rate_around_its_episode(load_benchmark):
    bench = load_benchmark("bench_planning")
    # 1 s of predicting at 100 GFLOP/s matmul and 1 s at 200 could have done 300 GFLOP; the model did 150 (the
    # compiling first plan left out)
    assert bench.matmul_fraction([10.0, 50.0, 100.0], [40.0, 1.0, 1.0], [100.0, 100.0, 200.0]) == pytest.approx(0.5)
    assert bench.matmul_fraction([50.0], [1.0], [100.0]) == pytest.approx(0.5)  # one plan: itself
