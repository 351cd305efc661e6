# vmpc bench recipes/bench/push-seen.yaml --set bench.out=runs/bench/push-seen-icem60 --set 'bench.methods={sna-icem60: {recipe: recipes/sna_expdist.yaml, overrides: ["optimizer={type: icem, iterations: 3, samples: 60, elites: 10, population_decay: 1.5, noise_beta: 2.0, warm_start: true}"]}, sna-icem60-s100: {recipe: recipes/sna_expdist.yaml, overrides: ["optimizer={type: icem, iterations: 3, samples: 60, elites: 10, population_decay: 1.5, noise_beta: 2.0, warm_start: true}", seed=100]}, sna-icem60-s200: {recipe: recipes/sna_expdist.yaml, overrides: ["optimizer={type: icem, iterations: 3, samples: 60, elites: 10, population_decay: 1.5, noise_beta: 2.0, warm_start: true}", seed=200]}, sna-icem60-s300: {recipe: recipes/sna_expdist.yaml, overrides: ["optimizer={type: icem, iterations: 3, samples: 60, elites: 10, population_decay: 1.5, noise_beta: 2.0, warm_start: true}", seed=300]}}'
vmpc: 1
name: bench-push-seen
description: 'Table 1, seen objects: 20 single-object pushes, the arm starting behind
  the object'
bench:
  suite: push-seen
  methods:
    sna-icem60:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - 'optimizer={type: icem, iterations: 3, samples: 60, elites: 10, population_decay:
        1.5, noise_beta: 2.0, warm_start: true}'
    sna-icem60-s100:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - 'optimizer={type: icem, iterations: 3, samples: 60, elites: 10, population_decay:
        1.5, noise_beta: 2.0, warm_start: true}'
      - seed=100
    sna-icem60-s200:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - 'optimizer={type: icem, iterations: 3, samples: 60, elites: 10, population_decay:
        1.5, noise_beta: 2.0, warm_start: true}'
      - seed=200
    sna-icem60-s300:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - 'optimizer={type: icem, iterations: 3, samples: 60, elites: 10, population_decay:
        1.5, noise_beta: 2.0, warm_start: true}'
      - seed=300
  episodes: null
  first: 0
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/push-seen-icem60
  media: false
