# vmpc bench recipes/bench/push-unseen.yaml --episodes 8 --set bench.out=runs/bench/new-unseen --set 'bench.methods={random: recipes/random.yaml, expert: recipes/expert.yaml, sna-exec3-warm: {recipe: recipes/sna_expdist.yaml, overrides: [optimizer.warm_start=true]}}'
vmpc: 1
name: bench-push-unseen
description: 'Table 1, unseen objects: 20 single-object pushes of objects absent from
  the training data'
bench:
  suite: push-unseen
  methods:
    random:
      recipe: recipes/random.yaml
      overrides: []
    expert:
      recipe: recipes/expert.yaml
      overrides: []
    sna-exec3-warm:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - optimizer.warm_start=true
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/new-unseen
  media: false
