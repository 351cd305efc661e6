# vmpc bench recipes/bench/stationary-seen.yaml --set bench.out=runs/bench/stationary-seen-v2-s200 --set 'bench.methods={sna-expdist-s200: {recipe: recipes/sna_expdist.yaml, overrides: [seed=200]}, dna-expdist-s200: {recipe: recipes/dna_expdist.yaml, overrides: [seed=200]}, sna-expdist-s300: {recipe: recipes/sna_expdist.yaml, overrides: [seed=300]}, dna-expdist-s300: {recipe: recipes/dna_expdist.yaml, overrides: [seed=300]}}'
vmpc: 1
name: bench-stationary-seen
description: 'Table 2, seen objects: push one object while a second one''s pixel must
  stay put'
bench:
  suite: stationary-seen
  methods:
    sna-expdist-s200:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - seed=200
    dna-expdist-s200:
      recipe: recipes/dna_expdist.yaml
      overrides:
      - seed=200
    sna-expdist-s300:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - seed=300
    dna-expdist-s300:
      recipe: recipes/dna_expdist.yaml
      overrides:
      - seed=300
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/stationary-seen-v2-s200
  media: false
