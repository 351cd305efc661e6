vmpc: 1
name: bench-stationary-unseen
description: 'Table 2, unseen objects: push one object while a second one''s pixel
  must stay put'
bench:
  suite: stationary-unseen
  methods:
    dna-expdist:
      recipe: recipes/dna_expdist.yaml
      overrides: []
    sna-expdist:
      recipe: recipes/sna_expdist.yaml
      overrides: []
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/stationary-unseen
  media: false
