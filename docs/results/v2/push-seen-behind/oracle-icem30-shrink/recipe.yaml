# vmpc -q bench recipes/bench/push-seen.yaml --set bench.out=/tmp/s/seen-oracle-icem30-shrink --set 'bench.methods={oracle-icem30-shrink: {recipe: recipes/oracle_expdist.yaml, overrides: ["optimizer={type: icem, iterations: 3, samples: 30, elites: 8, population_decay: 1.5, noise_beta: 2.0, warm_start: true}", mpc.shrink_horizon=true]}}'
vmpc: 1
name: bench-push-seen
description: 'Table 1, seen objects: 20 single-object pushes, the arm starting behind
  the object'
bench:
  suite: push-seen
  methods:
    oracle-icem30-shrink:
      recipe: recipes/oracle_expdist.yaml
      overrides:
      - 'optimizer={type: icem, iterations: 3, samples: 30, elites: 8, population_decay:
        1.5, noise_beta: 2.0, warm_start: true}'
      - mpc.shrink_horizon=true
  episodes: null
  first: 0
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /tmp/s/seen-oracle-icem30-shrink
  media: false
