# vmpc bench recipes/bench/push-seen.yaml --set bench.out=runs/bench/seen-dna --set 'bench.methods={dna-expdist: recipes/dna_expdist.yaml}'
vmpc: 1
name: bench-push-seen
description: 'Table 1, seen objects: 20 single-object pushes, the arm starting behind
  the object'
bench:
  suite: push-seen
  methods:
    dna-expdist:
      recipe: recipes/dna_expdist.yaml
      overrides: []
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/seen-dna
  media: false
