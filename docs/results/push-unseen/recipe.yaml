vmpc: 1
name: bench-push-unseen
description: 'Table 1, unseen objects: 20 single-object pushes of objects absent from
  the training data'
bench:
  suite: push-unseen
  methods:
    random:
      recipe: recipes/random.yaml
      overrides: []
    dna-neglogprob:
      recipe: recipes/dna_neglogprob.yaml
      overrides: []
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
  out: /work/main/runs/bench/push-unseen
  media: false
