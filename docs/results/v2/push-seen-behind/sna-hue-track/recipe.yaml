# vmpc bench recipes/bench/push-seen.yaml --set bench.out=runs/bench/near-seen-hue-track --set 'bench.methods={sna-hue-track: {recipe: recipes/sna_expdist.yaml, overrides: [mpc.pixel_tracking=appearance]}}'
vmpc: 1
name: bench-push-seen
description: 'Table 1, seen objects: 20 single-object pushes, the arm starting behind
  the object'
bench:
  suite: push-seen
  methods:
    sna-hue-track:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - mpc.pixel_tracking=appearance
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/near-seen-hue-track
  media: false
