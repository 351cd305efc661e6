# push-seen with the arm starting anywhere clear of the object (9-30 cm away): a planner must first find the
# object (the earlier push-seen suite, seed for seed)
# Run: vmpc bench recipes/bench/push-seen-anywhere.yaml [--episodes N] [--workers N]   (rerun to resume)
vmpc: 1
name: bench-push-seen-anywhere
description: "push-seen, the arm starting anywhere (9-30 cm from the object)"
bench:
  suite: push-seen-anywhere
  out: runs/bench/push-seen-anywhere
  workers: 2
  # The scene's second version: the SNA; the other predictors' planners (recipes/*_expdist.yaml, all
  # trained on this scene) have not been benchmarked on this suite: add them as in push-seen.yaml.
  methods:
    random: recipes/random.yaml
    expert: recipes/expert.yaml
    oracle-expdist: recipes/oracle_expdist.yaml
    sna-expdist: recipes/sna_expdist.yaml
