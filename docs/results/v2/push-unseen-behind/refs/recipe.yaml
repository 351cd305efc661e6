# vmpc bench recipes/bench/push-unseen.yaml --set bench.out=runs/bench/near-unseen-refs --set 'bench.methods={random: recipes/random.yaml, expert: recipes/expert.yaml}'
vmpc: 1
name: bench-push-unseen
description: 'Table 1, unseen objects: 20 pushes of objects absent from the training
  data, the arm starting behind the object'
bench:
  suite: push-unseen
  methods:
    random:
      recipe: recipes/random.yaml
      overrides: []
    expert:
      recipe: recipes/expert.yaml
      overrides: []
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/near-unseen-refs
  media: false
