# vmpc bench recipes/bench/push-unseen.yaml --set bench.out=runs/bench/unseen-noskip --set 'bench.methods={sna-noskip: {recipe: recipes/sna_expdist.yaml, overrides: [predictor.skip=dropped]}, sna-noskip-s100: {recipe: recipes/sna_expdist.yaml, overrides: [seed=100, predictor.skip=dropped]}}'
vmpc: 1
name: bench-push-unseen
description: 'Table 1, unseen objects: 20 pushes of objects absent from the training
  data, the arm starting behind the object'
bench:
  suite: push-unseen
  methods:
    sna-noskip:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - predictor.skip=dropped
    sna-noskip-s100:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - seed=100
      - predictor.skip=dropped
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/unseen-noskip
  media: false
