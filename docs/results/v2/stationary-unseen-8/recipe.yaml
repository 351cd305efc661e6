# vmpc -q bench recipes/bench/stationary-unseen.yaml --set bench.out=runs/bench/stationary-unseen-8 --set 'bench.methods={random: recipes/random.yaml, expert: recipes/expert.yaml, sna-expdist: recipes/sna_expdist.yaml}' --workers 2
vmpc: 1
name: bench-stationary-unseen
description: 'Table 2, unseen objects: push one object while a second one''s pixel
  must stay put'
bench:
  suite: stationary-unseen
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
  out: /work/main/runs/bench/stationary-unseen-8
  media: false
