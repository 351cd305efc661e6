# vmpc bench recipes/bench/push-unseen.yaml --set bench.out=runs/bench/push-unseen-sna-v3-s100 --set 'bench.methods={sna-v3-s100: {recipe: recipes/sna_expdist.yaml, overrides: [predictor.checkpoint=runs/train-sna-v3/sna-push64.pt, seed=100]}}'
vmpc: 1
name: bench-push-unseen
description: 'Table 1, unseen objects: 20 pushes of objects absent from the training
  data, the arm starting behind the object'
bench:
  suite: push-unseen
  methods:
    sna-v3-s100:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - predictor.checkpoint=runs/train-sna-v3/sna-push64.pt
      - seed=100
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/push-unseen-sna-v3-s100
  media: false
