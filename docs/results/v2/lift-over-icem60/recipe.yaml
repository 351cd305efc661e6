# vmpc -q bench recipes/bench/lift-over.yaml --set bench.out=runs/bench/lift-over-icem60 --set 'bench.methods={sna-expdist: recipes/sna_expdist.yaml}'
vmpc: 1
name: bench-lift-over
description: 'Lift-over: a wall of two objects between arm and target; references,
  the SNA with and without lifts, the DNA'
bench:
  suite: lift-over
  methods:
    sna-expdist:
      recipe: recipes/sna_expdist.yaml
      overrides: []
  episodes: null
  first: 0
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/lift-over-icem60
  media: false
