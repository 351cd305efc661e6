# vmpc bench recipes/bench/lift-over.yaml --set bench.out=runs/bench/lift-over-v2-oracle --set 'bench.methods={oracle-expdist: recipes/oracle_expdist.yaml}'
vmpc: 1
name: bench-lift-over
description: 'Lift-over: a wall of two objects between arm and target; references,
  the SNA with and without lifts, the DNA'
bench:
  suite: lift-over
  methods:
    oracle-expdist:
      recipe: recipes/oracle_expdist.yaml
      overrides: []
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/lift-over-v2-oracle
  media: false
