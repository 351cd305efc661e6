# vmpc bench recipes/bench/push-unseen.yaml --set bench.out=runs/bench/unseen-practice2-patch --set 'bench.methods={sna-practice2-patch: {recipe: recipes/sna_expdist.yaml, overrides: [predictor.checkpoint=runs/train-sna-practice2/sna-push64.pt, '"'"'mpc.designated_patch=[[2,0],[4,0],[2,-2],[2,2]]'"'"']}, sna-practice2-patch-s100: {recipe: recipes/sna_expdist.yaml, overrides: [seed=100, predictor.checkpoint=runs/train-sna-practice2/sna-push64.pt, '"'"'mpc.designated_patch=[[2,0],[4,0],[2,-2],[2,2]]'"'"']}, sna-practice2-patch-s200: {recipe: recipes/sna_expdist.yaml, overrides: [seed=200, predictor.checkpoint=runs/train-sna-practice2/sna-push64.pt, '"'"'mpc.designated_patch=[[2,0],[4,0],[2,-2],[2,2]]'"'"']}, sna-practice2-patch-s300: {recipe: recipes/sna_expdist.yaml, overrides: [seed=300, predictor.checkpoint=runs/train-sna-practice2/sna-push64.pt, '"'"'mpc.designated_patch=[[2,0],[4,0],[2,-2],[2,2]]'"'"']}}'
vmpc: 1
name: bench-push-unseen
description: 'Table 1, unseen objects: 20 pushes of objects absent from the training
  data, the arm starting behind the object'
bench:
  suite: push-unseen
  methods:
    sna-practice2-patch:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - predictor.checkpoint=runs/train-sna-practice2/sna-push64.pt
      - mpc.designated_patch=[[2,0],[4,0],[2,-2],[2,2]]
    sna-practice2-patch-s100:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - seed=100
      - predictor.checkpoint=runs/train-sna-practice2/sna-push64.pt
      - mpc.designated_patch=[[2,0],[4,0],[2,-2],[2,2]]
    sna-practice2-patch-s200:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - seed=200
      - predictor.checkpoint=runs/train-sna-practice2/sna-push64.pt
      - mpc.designated_patch=[[2,0],[4,0],[2,-2],[2,2]]
    sna-practice2-patch-s300:
      recipe: recipes/sna_expdist.yaml
      overrides:
      - seed=300
      - predictor.checkpoint=runs/train-sna-practice2/sna-push64.pt
      - mpc.designated_patch=[[2,0],[4,0],[2,-2],[2,2]]
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/unseen-practice2-patch
  media: false
