# vmpc bench recipes/bench/push-seen.yaml --episodes 8 --set bench.out=runs/bench/new-seen --set 'bench.methods={sna-exec3: {recipe: recipes/sna_expdist.yaml, overrides: [optimizer.warm_start=false]}, sna-exec3-warm: {recipe: recipes/sna_expdist.yaml, overrides: [optimizer.warm_start=true]}}'
vmpc: 1
name: bench-push-seen
description: 'Table 1, seen objects: 20 single-object pushes; random, expert and oracle
  references, and SNA'
bench:
  suite: push-seen
  methods:
    sna-exec3:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - optimizer.warm_start=false
    sna-exec3-warm:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - optimizer.warm_start=true
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/new-seen
  media: false
