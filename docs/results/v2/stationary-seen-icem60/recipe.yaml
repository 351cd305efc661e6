# vmpc -q bench recipes/bench/stationary-seen.yaml --set bench.out=runs/bench/stationary-seen-icem60 --set 'bench.methods={sna-expdist: recipes/sna_expdist.yaml}'
vmpc: 1
name: bench-stationary-seen
description: 'Table 2, seen objects: push one object while a second one''s pixel must
  stay put'
bench:
  suite: stationary-seen
  methods:
    sna-expdist:
      recipe: recipes/sna_expdist.yaml
      overrides: []
  episodes: null
  first: 0
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/stationary-seen-icem60
  media: false
