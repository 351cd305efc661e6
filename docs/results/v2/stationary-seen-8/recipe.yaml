# vmpc -q bench recipes/bench/stationary-seen.yaml --set bench.out=runs/bench/stationary-seen-8 --set 'bench.methods={random: recipes/random.yaml, expert: recipes/expert.yaml, sna-expdist: recipes/sna_expdist.yaml}' --workers 2
vmpc: 1
name: bench-stationary-seen
description: 'Table 2, seen objects: push one object while a second one''s pixel must
  stay put'
bench:
  suite: stationary-seen
  methods:
    random:
      recipe: recipes/random.yaml
      overrides: []
    expert:
      recipe: recipes/expert.yaml
      overrides: []
    sna-expdist:
      recipe: recipes/sna_expdist.yaml
      overrides: []
  episodes: null
  first: 0
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/stationary-seen-8
  media: false
