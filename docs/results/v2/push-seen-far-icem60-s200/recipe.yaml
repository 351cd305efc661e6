# vmpc bench recipes/bench/push-seen-far.yaml --set bench.out=runs/bench/push-seen-far-icem60-s200 --set 'bench.methods={sna-icem60-s200: {recipe: recipes/sna_expdist.yaml, overrides: [seed=200]}, sna-approach-icem60-s200: {recipe: recipes/sna_approach.yaml, overrides: [seed=200]}}'
vmpc: 1
name: bench-push-seen-far
description: 'The paper''s scale, seen objects: 20 pushes of 20-35 px, the arm anywhere,
  48 steps'
bench:
  suite: push-seen-far
  methods:
    sna-icem60-s200:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - seed=200
    sna-approach-icem60-s200:
      recipe: recipes/sna_approach.yaml
      overrides:
      - seed=200
  episodes: null
  first: 0
  workers: 2
  executor: multiprocessing
  overrides:
  - mpc.steps=48
  out: /work/main/runs/bench/push-seen-far-icem60-s200
  media: false
