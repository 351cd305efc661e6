# vmpc bench recipes/bench/push-seen.yaml --set bench.out=runs/bench/push-seen-dna-s200 --set 'bench.methods={dna-expdist-s200: {recipe: recipes/dna_expdist.yaml, overrides: [seed=200]}}'
vmpc: 1
name: bench-push-seen
description: 'Table 1, seen objects: 20 single-object pushes, the arm starting behind
  the object'
bench:
  suite: push-seen
  methods:
    dna-expdist-s200:
      recipe: recipes/dna_expdist.yaml
      overrides:
      - seed=200
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/push-seen-dna-s200
  media: false
