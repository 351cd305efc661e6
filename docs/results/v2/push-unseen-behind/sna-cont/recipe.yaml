# vmpc bench recipes/bench/push-unseen.yaml --set bench.out=runs/bench/unseen-cont --set 'bench.methods={sna-cont: {recipe: recipes/sna_continuous.yaml}, sna-cont-s100: {recipe: recipes/sna_continuous.yaml, overrides: [seed=100]}}'
vmpc: 1
name: bench-push-unseen
description: 'Table 1, unseen objects: 20 pushes of objects absent from the training
  data, the arm starting behind the object'
bench:
  suite: push-unseen
  methods:
    sna-cont:
      recipe: recipes/sna_continuous.yaml
      overrides: []
    sna-cont-s100:
      recipe: recipes/sna_continuous.yaml
      overrides:
      - seed=100
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/unseen-cont
  media: false
