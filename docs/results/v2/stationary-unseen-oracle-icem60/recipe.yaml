# vmpc bench recipes/bench/stationary-unseen.yaml --set bench.out=runs/bench/stationary-unseen-oracle-icem60 --set 'bench.methods={oracle-icem60: {recipe: recipes/oracle_expdist.yaml, overrides: ["optimizer={type: icem, iterations: 3, samples: 60, elites: 10, population_decay: 1.5, noise_beta: 2.0, warm_start: true}"]}}'
vmpc: 1
name: bench-stationary-unseen
description: 'Table 2, unseen objects: push one object while a second one''s pixel
  must stay put'
bench:
  suite: stationary-unseen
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
  out: /work/main/runs/bench/stationary-unseen-oracle-icem60
  media: false
