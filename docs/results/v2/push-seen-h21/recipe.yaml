# vmpc bench recipes/bench/push-seen.yaml --episodes 8 --set bench.out=runs/bench/h21-seen8 --set 'bench.methods={sna-h21: {recipe: recipes/sna_expdist.yaml, overrides: [mpc.horizon=21]}, sna-h21-track: {recipe: recipes/sna_expdist.yaml, overrides: [mpc.horizon=21, mpc.pixel_tracking=appearance]}}'
vmpc: 1
name: bench-push-seen
description: 'Table 1, seen objects: 20 single-object pushes; random, expert and oracle
  references, and SNA'
bench:
  suite: push-seen
  methods:
    sna-h21:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - mpc.horizon=21
    sna-h21-track:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - mpc.horizon=21
      - mpc.pixel_tracking=appearance
  episodes: 8
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/h21-seen8
  media: false
