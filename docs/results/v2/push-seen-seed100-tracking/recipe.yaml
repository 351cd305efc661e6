# vmpc bench recipes/bench/push-seen.yaml --episodes 16 --set bench.out=runs/bench/seed100-seen8 --set 'bench.methods={sna-s100: {recipe: recipes/sna_expdist.yaml, overrides: [seed=100]}, sna-track-s100: {recipe: recipes/sna_expdist.yaml, overrides: [seed=100, mpc.pixel_tracking=appearance]}}'
vmpc: 1
name: bench-push-seen
description: 'Table 1, seen objects: 20 single-object pushes; random, expert and oracle
  references, and SNA'
bench:
  suite: push-seen
  methods:
    sna-s100:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - seed=100
    sna-track-s100:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - seed=100
      - mpc.pixel_tracking=appearance
  episodes: 16
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/seed100-seen8
  media: false
