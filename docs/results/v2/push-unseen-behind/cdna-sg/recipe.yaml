# vmpc bench recipes/bench/push-unseen.yaml --set bench.out=runs/bench/push-unseen-cdna-sg --set 'bench.methods={cdna-expdist: recipes/cdna_expdist.yaml, sna-general-expdist: recipes/sna_general_expdist.yaml}'
vmpc: 1
name: bench-push-unseen
description: 'Table 1, unseen objects: 20 pushes of objects absent from the training
  data, the arm starting behind the object'
bench:
  suite: push-unseen
  methods:
    cdna-expdist:
      recipe: recipes/cdna_expdist.yaml
      overrides: []
    sna-general-expdist:
      recipe: recipes/sna_general_expdist.yaml
      overrides: []
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/push-unseen-cdna-sg
  media: false
