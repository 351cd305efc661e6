# vmpc bench recipes/bench/push-unseen.yaml --set bench.out=runs/bench/push-unseen-sna-ex1 --set 'bench.methods={sna-expdist-ex1: {recipe: recipes/sna_expdist.yaml, overrides: [mpc.execute_steps=1]}}'
vmpc: 1
name: bench-push-unseen
description: 'Table 1, unseen objects: 20 pushes of objects absent from the training
  data, the arm starting behind the object'
bench:
  suite: push-unseen
  methods:
    sna-expdist-ex1:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - mpc.execute_steps=1
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/push-unseen-sna-ex1
  media: false
