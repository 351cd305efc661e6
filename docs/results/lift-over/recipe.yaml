vmpc: 1
name: bench-lift-over
description: 'Lift ablation: a wall of two objects between arm and target; hybrid
  lift vs continuous actions'
bench:
  suite: lift-over
  methods:
    sna-expdist:
      recipe: recipes/sna_expdist.yaml
      overrides: []
    sna-continuous:
      recipe: recipes/sna_continuous.yaml
      overrides: []
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/lift-over
  media: false
