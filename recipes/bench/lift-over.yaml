# Lift ablation: a wall of two objects between arm and target; hybrid lift vs continuous actions
# Run: vmpc bench recipes/bench/lift-over.yaml [--episodes N] [--workers N]   (rerun to resume)
vmpc: 1
name: bench-lift-over
description: "Lift ablation: a wall of two objects between arm and target; hybrid lift vs continuous actions"
bench:
  suite: lift-over
  out: runs/bench/lift-over
  workers: 2
  methods:
    sna-expdist: recipes/sna_expdist.yaml
    sna-continuous: recipes/sna_continuous.yaml
