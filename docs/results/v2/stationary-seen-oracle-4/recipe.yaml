# vmpc -q bench recipes/bench/stationary-seen.yaml --set bench.first=4 --set bench.out=runs/bench/stationary-seen-oracle-4 --set 'bench.methods={oracle-expdist: {recipe: recipes/oracle_expdist.yaml, overrides: [predictor.workers=1]}}' --workers 2
vmpc: 1
name: bench-stationary-seen
description: 'Table 2, seen objects: push one object while a second one''s pixel must
  stay put'
bench:
  suite: stationary-seen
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
  out: /work/main/runs/bench/stationary-seen-oracle-4
  media: false
