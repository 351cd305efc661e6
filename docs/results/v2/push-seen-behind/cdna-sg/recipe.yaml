# vmpc bench recipes/bench/push-seen.yaml --set bench.out=runs/bench/push-seen-cdna-sg --set 'bench.methods={cdna-expdist: recipes/cdna_expdist.yaml, sna-general-expdist: recipes/sna_general_expdist.yaml}'
vmpc: 1
name: bench-push-seen
description: 'Table 1, seen objects: 20 single-object pushes, the arm starting behind
  the object'
bench:
  suite: push-seen
  methods:
    cdna-expdist:
      recipe: recipes/cdna_expdist.yaml
      overrides: []
    sna-general-expdist:
      recipe: recipes/sna_general_expdist.yaml
      overrides: []
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/push-seen-cdna-sg
  media: false
