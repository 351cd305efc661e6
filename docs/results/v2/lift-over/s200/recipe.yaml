# vmpc bench recipes/bench/lift-over.yaml --set bench.out=runs/bench/lift-over-v2-s200 --set 'bench.methods={sna-expdist-s200: {recipe: recipes/sna_expdist.yaml, overrides: [seed=200]}, dna-expdist-s200: {recipe: recipes/dna_expdist.yaml, overrides: [seed=200]}, sna-expdist-s300: {recipe: recipes/sna_expdist.yaml, overrides: [seed=300]}, dna-expdist-s300: {recipe: recipes/dna_expdist.yaml, overrides: [seed=300]}, sna-continuous-s200: {recipe: recipes/sna_continuous.yaml, overrides: [seed=200]}, sna-continuous-s300: {recipe: recipes/sna_continuous.yaml, overrides: [seed=300]}}'
vmpc: 1
name: bench-lift-over
description: 'Lift-over: a wall of two objects between arm and target; references,
  the SNA with and without lifts, the DNA'
bench:
  suite: lift-over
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
    sna-continuous-s200:
      recipe: recipes/sna_continuous.yaml
      overrides:
      - seed=200
    sna-continuous-s300:
      recipe: recipes/sna_continuous.yaml
      overrides:
      - seed=300
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/lift-over-v2-s200
  media: false
