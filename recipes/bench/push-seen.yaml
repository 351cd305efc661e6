# Table 1, seen objects: 20 single-object pushes; random actions, the scripted expert and the true-physics oracle
# Run: vmpc bench recipes/bench/push-seen.yaml [--episodes N] [--workers N]   (rerun to resume)
vmpc: 1
name: bench-push-seen
description: "Table 1, seen objects: 20 single-object pushes; random, expert and oracle references"
bench:
  suite: push-seen
  out: runs/bench/push-seen
  workers: 2
  # The scene's second version: the learned predictors return here once retrained on its data
  # (recipes/train_*.yaml); the shipped checkpoints plan in the first version (their own recipes).
  methods:
    random: recipes/random.yaml
    expert: recipes/expert.yaml
    oracle-expdist: recipes/oracle_expdist.yaml
