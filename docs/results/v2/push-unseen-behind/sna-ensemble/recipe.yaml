# vmpc bench recipes/bench/push-unseen.yaml --set bench.out=runs/bench/unseen-ensemble --set 'bench.methods={sna-ensemble: {recipe: recipes/sna_ensemble.yaml}}'
vmpc: 1
name: bench-push-unseen
description: 'Table 1, unseen objects: 20 pushes of objects absent from the training
  data, the arm starting behind the object'
bench:
  suite: push-unseen
  methods:
    sna-ensemble:
      recipe: recipes/sna_ensemble.yaml
      overrides: []
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/unseen-ensemble
  media: false
