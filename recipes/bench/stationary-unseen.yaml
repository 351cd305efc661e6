# Table 2, unseen objects: push one object while a second one's pixel must stay put
# Run: vmpc bench recipes/bench/stationary-unseen.yaml [--episodes N] [--workers N]   (rerun to resume)
vmpc: 1
name: bench-stationary-unseen
description: "Table 2, unseen objects: push one object while a second one's pixel must stay put"
bench:
  suite: stationary-unseen
  out: runs/bench/stationary-unseen
  workers: 2
  # The scene's second version: the references, the SNA and the DNA (docs/results.md); the other learned
  # planners (recipes/*_expdist.yaml) have not been benchmarked on this suite: add them as in push-seen.yaml.
  methods:
    random: recipes/random.yaml
    expert: recipes/expert.yaml
    oracle-expdist: recipes/oracle_expdist.yaml
    sna-expdist: recipes/sna_expdist.yaml
    dna-expdist: recipes/dna_expdist.yaml
