# vmpc -q bench recipes/bench/push-seen-far.yaml --episodes 4 --set bench.out=/tmp/s/far-oracle-shrink --set 'bench.methods={oracle-icem-approach: {recipe: recipes/oracle_expdist.yaml, overrides: ["cost={type: weighted-sum, terms: [{type: expected-distance}, {type: approach, weight: 2.0}]}"]}}'
vmpc: 1
name: bench-push-seen-far
description: 'The paper''s scale, seen objects: 20 pushes of 20-35 px, the arm anywhere,
  48 steps'
bench:
  suite: push-seen-far
  methods:
    oracle-icem-approach:
      recipe: recipes/oracle_expdist.yaml
      overrides:
      - 'cost={type: weighted-sum, terms: [{type: expected-distance}, {type: approach,
        weight: 2.0}]}'
  episodes: 4
  first: 0
  workers: 2
  executor: multiprocessing
  overrides:
  - mpc.steps=48
  out: /tmp/s/far-oracle-shrink
  media: false
