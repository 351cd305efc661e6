# vmpc bench recipes/bench/push-unseen.yaml --set bench.out=runs/bench/unseen-ens-dna --set 'bench.methods={sna-dna-ensemble: {recipe: recipes/sna_ensemble.yaml, overrides: ['"'"'predictor.checkpoints=[checkpoints/sna-push64.pt, checkpoints/dna-push64.pt]'"'"']}}'
vmpc: 1
name: bench-push-unseen
description: 'Table 1, unseen objects: 20 pushes of objects absent from the training
  data, the arm starting behind the object'
bench:
  suite: push-unseen
  methods:
    sna-dna-ensemble:
      recipe: recipes/sna_ensemble.yaml
      overrides:
      - predictor.checkpoints=[checkpoints/sna-push64.pt, checkpoints/dna-push64.pt]
  episodes: null
  workers: 2
  executor: multiprocessing
  overrides: []
  out: /work/main/runs/bench/unseen-ens-dna
  media: false
