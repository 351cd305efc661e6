# vmpc -q bench recipes/bench/push-seen-anywhere.yaml --set bench.out=/tmp/s/anywhere-approach --set 'bench.methods={sna-approach: recipes/sna_approach.yaml, sna-approach-shrink: {recipe: recipes/sna_approach.yaml, overrides: [mpc.shrink_horizon=true]}}'
vmpc: 1
name: bench-push-seen-anywhere
description: push-seen, the arm starting anywhere (9-30 cm from the object)
bench:
  suite: push-seen-anywhere
  methods:
    sna-approach:
      recipe: recipes/sna_approach.yaml
      overrides: []
    sna-approach-shrink:
      recipe: recipes/sna_approach.yaml
      overrides:
      - mpc.shrink_horizon=true
  episodes: null
  first: 0
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /tmp/s/anywhere-approach
  media: false
