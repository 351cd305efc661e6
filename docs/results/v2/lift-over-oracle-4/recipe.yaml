# vmpc -q bench recipes/bench/lift-over.yaml --set bench.first=4 --set bench.out=runs/bench/lift-over-oracle-4 --set 'bench.methods={oracle-expdist: {recipe: recipes/oracle_expdist.yaml, overrides: [predictor.workers=1]}}' --workers 2
vmpc: 1
name: bench-lift-over
description: 'Lift-over: a wall of two objects between arm and target; references,
  the SNA with and without lifts, the DNA'
bench:
  suite: lift-over
  methods:
    oracle-expdist:
      recipe: recipes/oracle_expdist.yaml
      overrides:
      - predictor.workers=1
  episodes: null
  first: 4
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/lift-over-oracle-4
  media: false
