# vmpc bench recipes/bench/push-seen.yaml --episodes 8 --workers 2 --set bench.out=runs/bench/v3-seen --set 'bench.methods={sna-warm: {recipe: recipes/sna_expdist.yaml, overrides: [predictor.checkpoint=/work/main/runs/train-sna-v3/sna-push64.pt]}}'
vmpc: 1
name: bench-push-seen
description: 'Table 1, seen objects: 20 single-object pushes; random, expert and oracle
  references, and SNA'
bench:
  suite: push-seen
  methods:
    sna-warm:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - predictor.checkpoint=/work/main/runs/train-sna-v3/sna-push64.pt
  episodes: 8
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/v3-seen
  media: false
