# vmpc bench recipes/bench/push-unseen.yaml --set bench.out=runs/bench/unseen-patch --set 'bench.methods={sna-patch: {recipe: recipes/sna_expdist.yaml, overrides: ['"'"'mpc.designated_patch=[[2,0],[4,0],[2,-2],[2,2]]'"'"']}, sna-patch-s100: {recipe: recipes/sna_expdist.yaml, overrides: [seed=100, '"'"'mpc.designated_patch=[[2,0],[4,0],[2,-2],[2,2]]'"'"']}}'
vmpc: 1
name: bench-push-unseen
description: 'Table 1, unseen objects: 20 pushes of objects absent from the training
  data, the arm starting behind the object'
bench:
  suite: push-unseen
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
  out: /work/main/runs/bench/unseen-patch
  media: false
