# vmpc bench recipes/bench/push-unseen.yaml --set bench.out=runs/bench/unseen-dna --set 'bench.methods={dna-expdist: recipes/dna_expdist.yaml}'
vmpc: 1
name: bench-push-unseen
description: 'Table 1, unseen objects: 20 pushes of objects absent from the training
  data, the arm starting behind the object'
bench:
  suite: push-unseen
  methods:
    dna-expdist:
      recipe: recipes/dna_expdist.yaml
      overrides: []
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/unseen-dna
  media: false
