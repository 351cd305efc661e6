# vmpc -q bench recipes/bench/push-seen.yaml --set bench.out=/tmp/s/seen-shrink --set 'bench.methods={sna-shrink: {recipe: recipes/sna_expdist.yaml, overrides: [mpc.shrink_horizon=true]}, sna-shrink-s100: {recipe: recipes/sna_expdist.yaml, overrides: [mpc.shrink_horizon=true, seed=100]}, sna-shrink-s200: {recipe: recipes/sna_expdist.yaml, overrides: [mpc.shrink_horizon=true, seed=200]}, sna-shrink-s300: {recipe: recipes/sna_expdist.yaml, overrides: [mpc.shrink_horizon=true, seed=300]}}'
vmpc: 1
name: bench-push-seen
description: 'Table 1, seen objects: 20 single-object pushes, the arm starting behind
  the object'
bench:
  suite: push-seen
  methods:
    sna-shrink:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - mpc.shrink_horizon=true
    sna-shrink-s100:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - mpc.shrink_horizon=true
      - seed=100
    sna-shrink-s200:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - mpc.shrink_horizon=true
      - seed=200
    sna-shrink-s300:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - mpc.shrink_horizon=true
      - seed=300
  episodes: null
  first: 0
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /tmp/s/seen-shrink
  media: false
