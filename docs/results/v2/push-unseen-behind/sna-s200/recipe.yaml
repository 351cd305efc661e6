# vmpc bench recipes/bench/push-unseen.yaml --set bench.out=runs/bench/push-unseen-sna-s200 --set 'bench.methods={sna-expdist-s200: {recipe: recipes/sna_expdist.yaml, overrides: [seed=200]}}'
vmpc: 1
name: bench-push-unseen
description: 'Table 1, unseen objects: 20 pushes of objects absent from the training
  data, the arm starting behind the object'
bench:
  suite: push-unseen
  methods:
    sna-expdist-s200:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - seed=200
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/push-unseen-sna-s200
  media: false
