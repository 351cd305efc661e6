# vmpc bench recipes/bench/stationary-seen.yaml --set bench.out=runs/bench/stationary-seen-v2 --set 'bench.methods={random: recipes/random.yaml, expert: recipes/expert.yaml, sna-expdist: recipes/sna_expdist.yaml, dna-expdist: recipes/dna_expdist.yaml}'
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
    dna-expdist:
      recipe: recipes/dna_expdist.yaml
      overrides: []
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/stationary-seen-v2
  media: false
