# Lift-over: a wall of two objects between arm and target; the references of the second scene version
# Run: vmpc bench recipes/bench/lift-over.yaml [--episodes N] [--workers N]   (rerun to resume)
vmpc: 1
name: bench-lift-over
description: "Lift-over: a wall of two objects between arm and target; random, expert and oracle references"
bench:
  suite: lift-over
  out: runs/bench/lift-over
  workers: 2
  # The scene's second version: the references only; the learned planners (recipes/*_expdist.yaml, all
  # trained on this scene) have not been benchmarked on this suite: add them as in push-seen.yaml.
  methods:
    random: recipes/random.yaml
    expert: recipes/expert.yaml
    oracle-expdist: recipes/oracle_expdist.yaml
