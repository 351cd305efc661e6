# Lift-over: a wall of two objects between arm and target; references, the SNA with and without lifts, the DNA
# Run: vmpc bench recipes/bench/lift-over.yaml [--episodes N] [--workers N]   (rerun to resume)
vmpc: 1
name: bench-lift-over
description: "Lift-over: a wall of two objects between arm and target; references, the SNA with and without lifts, the DNA"
bench:
  suite: lift-over
  out: runs/bench/lift-over
  workers: 2
  # The scene's second version: the references, the SNA and the DNA (docs/results.md); the other learned
  # planners (recipes/*_expdist.yaml) have not been benchmarked on this suite: add them as in push-seen.yaml.
  methods:
    random: recipes/random.yaml
    expert: recipes/expert.yaml
    oracle-expdist: recipes/oracle_expdist.yaml
    sna-expdist: recipes/sna_expdist.yaml
    dna-expdist: recipes/dna_expdist.yaml
    sna-continuous: recipes/sna_continuous.yaml   # the lift ablation: the SNA's planner without lifts
