# vmpc bench recipes/bench/push-seen.yaml --episodes 20 --set bench.out=runs/bench/near-seen-oracle --set 'bench.methods={oracle-expdist: recipes/oracle_expdist.yaml}'
vmpc: 1
name: bench-push-seen
description: 'Table 1, seen objects: 20 single-object pushes, the arm starting behind
  the object'
bench:
  suite: push-seen
  methods:
    oracle-expdist:
      recipe: recipes/oracle_expdist.yaml
      overrides: []
  episodes: 20
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/near-seen-oracle
  media: false
