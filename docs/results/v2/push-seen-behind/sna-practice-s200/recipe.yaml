# vmpc bench recipes/bench/push-seen.yaml --set bench.out=runs/bench/seen-practice-s200 --set 'bench.methods={sna-practice-s200: {recipe: recipes/sna_expdist.yaml, overrides: [seed=200, predictor.checkpoint=runs/train-sna-practice/sna-push64.pt]}, sna-practice-s300: {recipe: recipes/sna_expdist.yaml, overrides: [seed=300, predictor.checkpoint=runs/train-sna-practice/sna-push64.pt]}}'
vmpc: 1
name: bench-push-seen
description: 'Table 1, seen objects: 20 single-object pushes, the arm starting behind
  the object'
bench:
  suite: push-seen
  methods:
    sna-practice-s200:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - seed=200
      - predictor.checkpoint=runs/train-sna-practice/sna-push64.pt
    sna-practice-s300:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - seed=300
      - predictor.checkpoint=runs/train-sna-practice/sna-push64.pt
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/seen-practice-s200
  media: false
