# vmpc bench recipes/bench/push-unseen.yaml --set bench.out=runs/bench/unseen-varied --set 'bench.methods={sna-varied: {recipe: recipes/sna_expdist.yaml, overrides: [predictor.checkpoint=runs/train-sna-varied/sna-push64.pt]}, sna-varied-s100: {recipe: recipes/sna_expdist.yaml, overrides: [seed=100, predictor.checkpoint=runs/train-sna-varied/sna-push64.pt]}, sna-varied-s200: {recipe: recipes/sna_expdist.yaml, overrides: [seed=200, predictor.checkpoint=runs/train-sna-varied/sna-push64.pt]}, sna-varied-s300: {recipe: recipes/sna_expdist.yaml, overrides: [seed=300, predictor.checkpoint=runs/train-sna-varied/sna-push64.pt]}}'
vmpc: 1
name: bench-push-unseen
description: 'Table 1, unseen objects: 20 pushes of objects absent from the training
  data, the arm starting behind the object'
bench:
  suite: push-unseen
  methods:
    sna-varied:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - predictor.checkpoint=runs/train-sna-varied/sna-push64.pt
    sna-varied-s100:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - seed=100
      - predictor.checkpoint=runs/train-sna-varied/sna-push64.pt
    sna-varied-s200:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - seed=200
      - predictor.checkpoint=runs/train-sna-varied/sna-push64.pt
    sna-varied-s300:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - seed=300
      - predictor.checkpoint=runs/train-sna-varied/sna-push64.pt
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/unseen-varied
  media: false
