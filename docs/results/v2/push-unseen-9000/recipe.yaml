# vmpc bench recipes/bench/push-unseen.yaml --episodes 8 --workers 2 --set bench.out=runs/bench/v3-unseen --set 'bench.methods={sna-warm: {recipe: recipes/sna_expdist.yaml, overrides: [predictor.checkpoint=/work/main/runs/train-sna-v3/sna-push64.pt]}}'
vmpc: 1
name: bench-push-unseen
description: 'Table 1, unseen objects: 20 single-object pushes of objects absent from
  the training data'
bench:
  suite: push-unseen
  methods:
    sna-warm:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - predictor.checkpoint=/work/main/runs/train-sna-v3/sna-push64.pt
  episodes: 8
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/v3-unseen
  media: false
