# vmpc -q bench recipes/bench/stationary-unseen.yaml --set bench.first=4 --set bench.out=runs/bench/stationary-unseen-oracle-4 --set 'bench.methods={oracle-expdist: {recipe: recipes/oracle_expdist.yaml, overrides: [predictor.workers=1]}}' --workers 2
vmpc: 1
name: bench-stationary-unseen
description: 'Table 2, unseen objects: push one object while a second one''s pixel
  must stay put'
bench:
  suite: stationary-unseen
  methods:
    oracle-expdist:
      recipe: recipes/oracle_expdist.yaml
      overrides:
      - predictor.workers=1
  episodes: null
  first: 4
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/stationary-unseen-oracle-4
  media: false
