# vmpc bench recipes/bench/push-seen.yaml --set bench.out=runs/bench/near-seen-refs --set 'bench.methods={random: recipes/random.yaml, expert: recipes/expert.yaml}'
vmpc: 1
name: bench-push-seen
description: 'Table 1, seen objects: 20 single-object pushes, the arm starting behind
  the object'
bench:
  suite: push-seen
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
  out: /work/main/runs/bench/near-seen-refs
  media: false
