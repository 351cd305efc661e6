# vmpc bench recipes/bench/stationary-seen.yaml --set bench.out=runs/bench/stationary-seen-v2-s100 --set 'bench.methods={sna-expdist-s100: {recipe: recipes/sna_expdist.yaml, overrides: [seed=100]}, dna-expdist-s100: {recipe: recipes/dna_expdist.yaml, overrides: [seed=100]}}'
vmpc: 1
name: bench-stationary-seen
description: 'Table 2, seen objects: push one object while a second one''s pixel must
  stay put'
bench:
  suite: stationary-seen
  methods:
    sna-expdist-s100:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - seed=100
    dna-expdist-s100:
      recipe: recipes/dna_expdist.yaml
      overrides:
      - seed=100
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/stationary-seen-v2-s100
  media: false
