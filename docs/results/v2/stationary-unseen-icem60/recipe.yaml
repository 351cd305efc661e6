# vmpc -q bench recipes/bench/stationary-unseen.yaml --set bench.out=runs/bench/stationary-unseen-icem60 --set 'bench.methods={sna-expdist: recipes/sna_expdist.yaml}'
vmpc: 1
name: bench-stationary-unseen
description: 'Table 2, unseen objects: push one object while a second one''s pixel
  must stay put'
bench:
  suite: stationary-unseen
  methods:
    sna-expdist:
      recipe: recipes/sna_expdist.yaml
      overrides: []
  episodes: null
  first: 0
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/stationary-unseen-icem60
  media: false
