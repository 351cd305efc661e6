# vmpc bench recipes/bench/push-unseen.yaml --episodes 8 --set bench.out=runs/bench/seed100-unseen8 --set 'bench.methods={sna-s100: {recipe: recipes/sna_expdist.yaml, overrides: [seed=100]}, sna-track-s100: {recipe: recipes/sna_expdist.yaml, overrides: [seed=100, mpc.pixel_tracking=appearance]}}'
vmpc: 1
name: bench-push-unseen
description: 'Table 1, unseen objects: 20 single-object pushes of objects absent from
  the training data'
bench:
  suite: push-unseen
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
  episodes: 8
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/seed100-unseen8
  media: false
