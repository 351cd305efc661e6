# Table 2, unseen objects: push one object while a second one's pixel must stay put
# Run: vmpc bench recipes/bench/stationary-unseen.yaml [--episodes N] [--workers N]   (rerun to resume)
vmpc: 1
name: bench-stationary-unseen
description: "Table 2, unseen objects: push one object while a second one's pixel must stay put"
bench:
  suite: stationary-unseen
  out: runs/bench/stationary-unseen
  workers: 2
  methods:
    dna-expdist: recipes/dna_expdist.yaml
    sna-expdist: recipes/sna_expdist.yaml
