# vmpc bench recipes/bench/push-unseen.yaml --set bench.out=runs/bench/unseen-select --set 'bench.methods={sna-cem-mean: {recipe: recipes/sna_expdist.yaml, overrides: [optimizer.select=mean]}, sna-mppi: runs/sna_mppi.yaml}'
vmpc: 1
name: bench-push-unseen
description: 'Table 1, unseen objects: 20 pushes of objects absent from the training
  data, the arm starting behind the object'
bench:
  suite: push-unseen
  methods:
    sna-cem-mean:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - optimizer.select=mean
    sna-mppi:
      recipe: runs/sna_mppi.yaml
      overrides: []
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/unseen-select
  media: false
