# vmpc bench recipes/bench/push-seen.yaml --episodes 16 --workers 2 --set bench.out=runs/bench/v3-seen16 --set 'bench.methods={random: recipes/random.yaml, expert: recipes/expert.yaml, sna-warm: recipes/sna_expdist.yaml}'
vmpc: 1
name: bench-push-seen
description: 'Table 1, seen objects: 20 single-object pushes; random, expert and oracle
  references, and SNA'
bench:
  suite: push-seen
  methods:
    random:
      recipe: recipes/random.yaml
      overrides: []
    expert:
      recipe: recipes/expert.yaml
      overrides: []
    sna-warm:
      recipe: recipes/sna_expdist.yaml
      overrides: []
  episodes: 16
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/v3-seen16
  media: false
