# vmpc -q bench recipes/bench/push-unseen.yaml --set bench.out=/tmp/s/unseen-shrink --set 'bench.methods={sna-shrink: {recipe: recipes/sna_expdist.yaml, overrides: [mpc.shrink_horizon=true]}, sna-shrink-s100: {recipe: recipes/sna_expdist.yaml, overrides: [mpc.shrink_horizon=true, seed=100]}, sna-shrink-s200: {recipe: recipes/sna_expdist.yaml, overrides: [mpc.shrink_horizon=true, seed=200]}, sna-shrink-s300: {recipe: recipes/sna_expdist.yaml, overrides: [mpc.shrink_horizon=true, seed=300]}}'
vmpc: 1
name: bench-push-unseen
description: 'Table 1, unseen objects: 20 pushes of objects absent from the training
  data, the arm starting behind the object'
bench:
  suite: push-unseen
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
  out: /tmp/s/unseen-shrink
  media: false
