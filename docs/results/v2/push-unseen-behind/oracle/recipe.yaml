# vmpc bench recipes/bench/push-unseen.yaml --episodes 20 --set bench.out=runs/bench/near-unseen-oracle --set 'bench.methods={oracle-expdist: recipes/oracle_expdist.yaml}'
vmpc: 1
name: bench-push-unseen
description: 'Table 1, unseen objects: 20 pushes of objects absent from the training
  data, the arm starting behind the object'
bench:
  suite: push-unseen
  methods:
    oracle-expdist:
      recipe: recipes/oracle_expdist.yaml
      overrides: []
  episodes: 20
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/near-unseen-oracle
  media: false
