# vmpc bench recipes/bench/push-seen.yaml --set bench.out=runs/bench/seen-icem --set 'bench.methods={sna-icem: {recipe: recipes/sna_expdist.yaml, overrides: ["optimizer={type: icem}"]}, sna-icem-s100: {recipe: recipes/sna_expdist.yaml, overrides: ["optimizer={type: icem}", seed=100]}}'
vmpc: 1
name: bench-push-seen
description: 'Table 1, seen objects: 20 single-object pushes, the arm starting behind
  the object'
bench:
  suite: push-seen
  methods:
    sna-icem:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - 'optimizer={type: icem}'
    sna-icem-s100:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - 'optimizer={type: icem}'
      - seed=100
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/seen-icem
  media: false
