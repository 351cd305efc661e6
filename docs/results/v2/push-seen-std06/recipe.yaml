# vmpc bench recipes/bench/push-seen.yaml --episodes 8 --set bench.out=runs/bench/std06-seen8 --set 'bench.methods={sna-std06: {recipe: recipes/sna_expdist.yaml, overrides: [sampler.initial_std_m=0.06]}}'
vmpc: 1
name: bench-push-seen
description: 'Table 1, seen objects: 20 single-object pushes; random, expert and oracle
  references, and SNA'
bench:
  suite: push-seen
  methods:
    sna-std06:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - sampler.initial_std_m=0.06
  episodes: 8
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/std06-seen8
  media: false
