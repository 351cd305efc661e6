# vmpc bench recipes/bench/push-seen.yaml --set bench.out=runs/bench/near-seen-hue --set 'bench.methods={sna-hue: {recipe: recipes/sna_expdist.yaml, overrides: [predictor.checkpoint=runs/train-sna-hue/sna-push64.pt]}}'
vmpc: 1
name: bench-push-seen
description: 'Table 1, seen objects: 20 single-object pushes, the arm starting behind
  the object'
bench:
  suite: push-seen
  methods:
    sna-hue:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - predictor.checkpoint=runs/train-sna-hue/sna-push64.pt
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/near-seen-hue
  media: false
