# vmpc bench recipes/bench/push-unseen.yaml --set bench.out=runs/bench/near-unseen-hue-track --set 'bench.methods={sna-hue-track: {recipe: recipes/sna_expdist.yaml, overrides: [mpc.pixel_tracking=appearance]}}'
vmpc: 1
name: bench-push-unseen
description: 'Table 1, unseen objects: 20 pushes of objects absent from the training
  data, the arm starting behind the object'
bench:
  suite: push-unseen
  methods:
    sna-hue-track:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - mpc.pixel_tracking=appearance
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/near-unseen-hue-track
  media: false
