# vmpc bench recipes/bench/push-unseen.yaml --set bench.out=runs/bench/push-unseen-cdna-sg-s100 --set 'bench.methods={cdna-expdist-s100: {recipe: recipes/cdna_expdist.yaml, overrides: [seed=100]}, sna-general-expdist-s100: {recipe: recipes/sna_general_expdist.yaml, overrides: [seed=100]}}'
vmpc: 1
name: bench-push-unseen
description: 'Table 1, unseen objects: 20 pushes of objects absent from the training
  data, the arm starting behind the object'
bench:
  suite: push-unseen
  methods:
    cdna-expdist-s100:
      recipe: recipes/cdna_expdist.yaml
      overrides:
      - seed=100
    sna-general-expdist-s100:
      recipe: recipes/sna_general_expdist.yaml
      overrides:
      - seed=100
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/push-unseen-cdna-sg-s100
  media: false
