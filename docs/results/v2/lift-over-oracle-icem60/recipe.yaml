# vmpc bench recipes/bench/lift-over.yaml --set bench.out=runs/bench/lift-over-oracle-icem60 --set 'bench.methods={oracle-icem60: {recipe: recipes/oracle_expdist.yaml, overrides: ["optimizer={type: icem, iterations: 3, samples: 60, elites: 10, population_decay: 1.5, noise_beta: 2.0, warm_start: true}"]}}'
vmpc: 1
name: bench-lift-over
description: 'Lift-over: a wall of two objects between arm and target; references,
  the SNA with and without lifts, the DNA'
bench:
  suite: lift-over
  methods:
    oracle-icem60:
      recipe: recipes/oracle_expdist.yaml
      overrides:
      - 'optimizer={type: icem, iterations: 3, samples: 60, elites: 10, population_decay:
        1.5, noise_beta: 2.0, warm_start: true}'
  episodes: null
  first: 0
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/lift-over-oracle-icem60
  media: false
