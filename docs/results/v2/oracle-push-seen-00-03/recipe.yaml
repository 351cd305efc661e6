# vmpc bench recipes/bench/push-seen.yaml --episodes 4 --set bench.out=runs/bench/oracle-seen --set 'bench.methods={oracle-expdist: recipes/oracle_expdist.yaml}'
vmpc: 1
name: bench-push-seen
description: 'Table 1, seen objects: 20 single-object pushes; random, expert and oracle
  references, and SNA'
bench:
  suite: push-seen
  methods:
    oracle-expdist:
      recipe: recipes/oracle_expdist.yaml
      overrides: []
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/oracle-seen
  media: false
