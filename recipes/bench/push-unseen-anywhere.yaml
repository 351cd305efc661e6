# push-unseen with the arm starting anywhere clear of the object (9-30 cm away): a planner must first find the
# object (the earlier push-unseen suite, seed for seed)
# Run: vmpc bench recipes/bench/push-unseen-anywhere.yaml [--episodes N] [--workers N]   (rerun to resume)
vmpc: 1
name: bench-push-unseen-anywhere
description: "push-unseen, the arm starting anywhere (9-30 cm from the object)"
bench:
  suite: push-unseen-anywhere
  out: runs/bench/push-unseen-anywhere
  workers: 2
  # The scene's second version: the SNA; the other predictors' planners (recipes/*_expdist.yaml, all
  # trained on this scene) have not been benchmarked on this suite: add them as in push-seen.yaml.
  methods:
    random: recipes/random.yaml
    expert: recipes/expert.yaml
    oracle-expdist: recipes/oracle_expdist.yaml
    sna-expdist: recipes/sna_expdist.yaml
