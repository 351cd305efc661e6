# vmpc -q bench recipes/bench/push-unseen.yaml --set bench.out=/tmp/s/unseen-oracle-icem30-shrink --set 'bench.methods={oracle-icem30-shrink: {recipe: recipes/oracle_expdist.yaml, overrides: ["optimizer={type: icem, iterations: 3, samples: 30, elites: 8, population_decay: 1.5, noise_beta: 2.0, warm_start: true}", mpc.shrink_horizon=true]}}'
vmpc: 1
name: bench-push-unseen
description: 'Table 1, unseen objects: 20 pushes of objects absent from the training
  data, the arm starting behind the object'
bench:
  suite: push-unseen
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
  out: /tmp/s/unseen-oracle-icem30-shrink
  media: false
