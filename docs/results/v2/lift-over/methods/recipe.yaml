# vmpc bench recipes/bench/lift-over.yaml --set bench.out=runs/bench/lift-over-v2 --set 'bench.methods={random: recipes/random.yaml, expert: recipes/expert.yaml, sna-expdist: recipes/sna_expdist.yaml, dna-expdist: recipes/dna_expdist.yaml, sna-continuous: {recipe: recipes/sna_expdist.yaml, overrides: ['"'"'sampler={type: continuous}'"'"']}}'
vmpc: 1
name: bench-lift-over
description: 'Lift-over: a wall of two objects between arm and target; random, expert
  and oracle references'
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
    dna-expdist:
      recipe: recipes/dna_expdist.yaml
      overrides: []
    sna-continuous:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - 'sampler={type: continuous}'
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/lift-over-v2
  media: false
