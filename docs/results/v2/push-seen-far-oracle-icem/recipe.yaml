# vmpc bench recipes/bench/push-seen-far.yaml --set bench.out=runs/bench/push-seen-far-oracle-icem --set 'bench.methods={oracle-icem-approach: {recipe: recipes/oracle_expdist.yaml, overrides: ["optimizer={type: icem, iterations: 3, samples: 30, elites: 8, population_decay: 1.5, noise_beta: 2.0, warm_start: true}", "cost={type: weighted-sum, terms: [{type: expected-distance}, {type: approach, weight: 2.0}]}"]}}'
vmpc: 1
name: bench-push-seen-far
description: 'The paper''s scale, seen objects: 20 pushes of 20-35 px, the arm anywhere,
  48 steps'
bench:
  suite: push-seen-far
  methods:
    oracle-icem-approach:
      recipe: recipes/oracle_expdist.yaml
      overrides:
      - 'optimizer={type: icem, iterations: 3, samples: 30, elites: 8, population_decay:
        1.5, noise_beta: 2.0, warm_start: true}'
      - 'cost={type: weighted-sum, terms: [{type: expected-distance}, {type: approach,
        weight: 2.0}]}'
  episodes: null
  first: 0
  workers: 2
  executor: multiprocessing
  overrides:
  - mpc.steps=48
  out: /work/main/runs/bench/push-seen-far-oracle-icem
  media: false
