# Table 2, seen objects: push one object while a second one's pixel must stay put
# Run: vmpc bench recipes/bench/stationary-seen.yaml [--episodes N] [--workers N]   (rerun to resume)
vmpc: 1
name: bench-stationary-seen
description: "Table 2, seen objects: push one object while a second one's pixel must stay put"
bench:
  suite: stationary-seen
  out: runs/bench/stationary-seen
  workers: 2
  methods:
    dna-expdist: recipes/dna_expdist.yaml
    sna-expdist: recipes/sna_expdist.yaml
