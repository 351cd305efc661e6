# Table 1, unseen objects: 20 single-object pushes of objects absent from the training data
# Run: vmpc bench recipes/bench/push-unseen.yaml [--episodes N] [--workers N]   (rerun to resume)
vmpc: 1
name: bench-push-unseen
description: "Table 1, unseen objects: 20 single-object pushes of objects absent from the training data"
bench:
  suite: push-unseen
  out: runs/bench/push-unseen
  workers: 2
  methods:
    random: recipes/random.yaml
    dna-neglogprob: recipes/dna_neglogprob.yaml
    dna-expdist: recipes/dna_expdist.yaml
    sna-expdist: recipes/sna_expdist.yaml
