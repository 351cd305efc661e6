# vmpc bench recipes/bench/push-unseen.yaml --set bench.out=runs/bench/push-unseen-icem60 --set 'bench.methods={sna-icem60: {recipe: recipes/sna_expdist.yaml, overrides: ["optimizer={type: icem, iterations: 3, samples: 60, elites: 10, population_decay: 1.5, noise_beta: 2.0, warm_start: true}"]}, sna-icem60-s100: {recipe: recipes/sna_expdist.yaml, overrides: ["optimizer={type: icem, iterations: 3, samples: 60, elites: 10, population_decay: 1.5, noise_beta: 2.0, warm_start: true}", seed=100]}, sna-icem60-s200: {recipe: recipes/sna_expdist.yaml, overrides: ["optimizer={type: icem, iterations: 3, samples: 60, elites: 10, population_decay: 1.5, noise_beta: 2.0, warm_start: true}", seed=200]}, sna-icem60-s300: {recipe: recipes/sna_expdist.yaml, overrides: ["optimizer={type: icem, iterations: 3, samples: 60, elites: 10, population_decay: 1.5, noise_beta: 2.0, warm_start: true}", seed=300]}}'
vmpc: 1
name: bench-push-unseen
description: 'Table 1, unseen objects: 20 pushes of objects absent from the training
  data, the arm starting behind the object'
bench:
  suite: push-unseen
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
  out: /work/main/runs/bench/push-unseen-icem60
  media: false
