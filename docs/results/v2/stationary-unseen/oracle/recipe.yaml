# vmpc bench recipes/bench/stationary-unseen.yaml --set bench.out=runs/bench/stationary-unseen-v2-oracle --set 'bench.methods={oracle-expdist: recipes/oracle_expdist.yaml}'
vmpc: 1
name: bench-stationary-unseen
description: 'Table 2, unseen objects: push one object while a second one''s pixel
  must stay put'
bench:
  suite: stationary-unseen
  methods:
    oracle-expdist:
      recipe: recipes/oracle_expdist.yaml
      overrides: []
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/stationary-unseen-v2-oracle
  media: false
