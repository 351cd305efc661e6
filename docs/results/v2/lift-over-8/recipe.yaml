# vmpc -q bench recipes/bench/lift-over.yaml --set bench.out=runs/bench/lift-over-8 --set 'bench.methods={random: recipes/random.yaml, expert: recipes/expert.yaml, sna-expdist: recipes/sna_expdist.yaml}' --workers 2
vmpc: 1
name: bench-lift-over
description: 'Lift-over: a wall of two objects between arm and target; references,
  the SNA with and without lifts, the DNA'
bench:
  suite: lift-over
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
  out: /work/main/runs/bench/lift-over-8
  media: false
