# vmpc bench recipes/bench/lift-over.yaml --set bench.out=runs/bench/lift-over-v2-s100 --set 'bench.methods={sna-expdist-s100: {recipe: recipes/sna_expdist.yaml, overrides: [seed=100]}, dna-expdist-s100: {recipe: recipes/dna_expdist.yaml, overrides: [seed=100]}, sna-continuous-s100: {recipe: recipes/sna_continuous.yaml, overrides: [seed=100]}}'
vmpc: 1
name: bench-lift-over
description: 'Lift-over: a wall of two objects between arm and target; references,
  the SNA with and without lifts, the DNA'
bench:
  suite: lift-over
  methods:
    sna-expdist-s100:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - seed=100
    dna-expdist-s100:
      recipe: recipes/dna_expdist.yaml
      overrides:
      - seed=100
    sna-continuous-s100:
      recipe: recipes/sna_continuous.yaml
      overrides:
      - seed=100
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/lift-over-v2-s100
  media: false
