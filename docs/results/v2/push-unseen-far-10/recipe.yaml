# vmpc -q bench recipes/bench/push-unseen-far.yaml --set bench.first=10 --set bench.out=runs/bench/unseen-far-10 --set 'bench.methods={random: recipes/random.yaml, expert: recipes/expert.yaml, sna-expdist: recipes/sna_expdist.yaml, sna-approach: recipes/sna_approach.yaml}' --workers 2
vmpc: 1
name: bench-push-unseen-far
description: 'The paper''s scale, unseen objects: 20 pushes of 20-35 px, the arm anywhere,
  48 steps'
bench:
  suite: push-unseen-far
  methods:
    random:
      recipe: recipes/random.yaml
      overrides: []
    expert:
      recipe: recipes/expert.yaml
      overrides: []
    sna-expdist:
      recipe: recipes/sna_expdist.yaml
      overrides: []
    sna-approach:
      recipe: recipes/sna_approach.yaml
      overrides: []
  episodes: null
  first: 10
  workers: 2
  executor: multiprocessing
  overrides:
  - mpc.steps=48
  out: /work/main/runs/bench/unseen-far-10
  media: false
