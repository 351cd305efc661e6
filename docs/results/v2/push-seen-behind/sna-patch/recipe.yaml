# vmpc bench recipes/bench/push-seen.yaml --set bench.out=runs/bench/seen-patch --set 'bench.methods={sna-patch: {recipe: recipes/sna_expdist.yaml, overrides: ['"'"'mpc.designated_patch=[[2,0],[4,0],[2,-2],[2,2]]'"'"']}, sna-patch-s100: {recipe: recipes/sna_expdist.yaml, overrides: [seed=100, '"'"'mpc.designated_patch=[[2,0],[4,0],[2,-2],[2,2]]'"'"']}}'
vmpc: 1
name: bench-push-seen
description: 'Table 1, seen objects: 20 single-object pushes, the arm starting behind
  the object'
bench:
  suite: push-seen
  methods:
    sna-patch:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - mpc.designated_patch=[[2,0],[4,0],[2,-2],[2,2]]
    sna-patch-s100:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - seed=100
      - mpc.designated_patch=[[2,0],[4,0],[2,-2],[2,2]]
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/seen-patch
  media: false
