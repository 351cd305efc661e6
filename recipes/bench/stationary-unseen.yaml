# Table 2, unseen objects: push one object while a second one's pixel must stay put
# Run: vmpc bench recipes/bench/stationary-unseen.yaml [--episodes N] [--workers N]   (rerun to resume)
vmpc: 1
name: bench-stationary-unseen
description: "Table 2, unseen objects: push one object while a second one's pixel must stay put"
bench:
  suite: stationary-unseen
  out: runs/bench/stationary-unseen
  workers: 2
  # The scene's second version: the references only; the learned planners (recipes/*_expdist.yaml, all
  # trained on this scene) have not been benchmarked on this suite: add them as in push-seen.yaml.
  methods:
    random: recipes/random.yaml
    expert: recipes/expert.yaml
    oracle-expdist: recipes/oracle_expdist.yaml
