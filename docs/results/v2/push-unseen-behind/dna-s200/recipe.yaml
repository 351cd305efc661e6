# vmpc bench recipes/bench/push-unseen.yaml --set bench.out=runs/bench/push-unseen-dna-s200 --set 'bench.methods={dna-expdist-s200: {recipe: recipes/dna_expdist.yaml, overrides: [seed=200]}}'
vmpc: 1
name: bench-push-unseen
description: 'Table 1, unseen objects: 20 pushes of objects absent from the training
  data, the arm starting behind the object'
bench:
  suite: push-unseen
  methods:
    dna-expdist-s200:
      recipe: recipes/dna_expdist.yaml
      overrides:
      - seed=200
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/push-unseen-dna-s200
  media: false
