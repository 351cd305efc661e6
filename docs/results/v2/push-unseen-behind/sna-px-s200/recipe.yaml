# vmpc bench recipes/bench/push-unseen.yaml --set bench.out=runs/bench/push-unseen-sna-px-s200 --set 'bench.methods={sna-px-s200: {recipe: recipes/sna_expdist.yaml, overrides: [predictor.checkpoint=runs/train-sna-px/sna-push64.pt, seed=200]}, sna-px-s300: {recipe: recipes/sna_expdist.yaml, overrides: [predictor.checkpoint=runs/train-sna-px/sna-push64.pt, seed=300]}}'
vmpc: 1
name: bench-push-unseen
description: 'Table 1, unseen objects: 20 pushes of objects absent from the training
  data, the arm starting behind the object'
bench:
  suite: push-unseen
  methods:
    sna-px-s200:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - predictor.checkpoint=runs/train-sna-px/sna-push64.pt
      - seed=200
    sna-px-s300:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - predictor.checkpoint=runs/train-sna-px/sna-push64.pt
      - seed=300
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/push-unseen-sna-px-s200
  media: false
