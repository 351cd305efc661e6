# Table 1, seen objects: 20 single-object pushes; random actions vs DNA/SNA with the two costs
# Run: vmpc bench recipes/bench/push-seen.yaml [--episodes N] [--workers N]   (rerun to resume)
vmpc: 1
name: bench-push-seen
description: "Table 1, seen objects: 20 single-object pushes; random actions vs DNA/SNA with the two costs"
bench:
  suite: push-seen
  out: runs/bench/push-seen
  workers: 2
  methods:
    random: recipes/random.yaml
    dna-neglogprob: recipes/dna_neglogprob.yaml
    dna-expdist: recipes/dna_expdist.yaml
    sna-expdist: recipes/sna_expdist.yaml
