# vmpc bench recipes/bench/push-seen.yaml --set bench.out=runs/bench/push-seen-approach --set 'bench.methods={sna-approach-icem60: recipes/sna_approach.yaml, sna-approach-icem60-s100: {recipe: recipes/sna_approach.yaml, overrides: [seed=100]}, sna-approach-icem60-s200: {recipe: recipes/sna_approach.yaml, overrides: [seed=200]}, sna-approach-icem60-s300: {recipe: recipes/sna_approach.yaml, overrides: [seed=300]}}'
vmpc: 1
name: bench-push-seen
description: 'Table 1, seen objects: 20 single-object pushes, the arm starting behind
  the object'
bench:
  suite: push-seen
  methods:
    sna-approach-icem60:
      recipe: recipes/sna_approach.yaml
      overrides: []
    sna-approach-icem60-s100:
      recipe: recipes/sna_approach.yaml
      overrides:
      - seed=100
    sna-approach-icem60-s200:
      recipe: recipes/sna_approach.yaml
      overrides:
      - seed=200
    sna-approach-icem60-s300:
      recipe: recipes/sna_approach.yaml
      overrides:
      - seed=300
  episodes: null
  first: 0
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/push-seen-approach
  media: false
