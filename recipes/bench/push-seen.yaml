# Table 1, seen objects: 20 single-object pushes, the arm starting within 15 cm of the object, behind it;
# random actions, the scripted expert, the true-physics oracle and SNA
# Run: vmpc bench recipes/bench/push-seen.yaml [--episodes N] [--workers N]   (rerun to resume)
vmpc: 1
name: bench-push-seen
description: "Table 1, seen objects: 20 single-object pushes, the arm starting behind the object"
bench:
  suite: push-seen
  out: runs/bench/push-seen
  workers: 2
  # The scene's second version: all five predictors retrained on its data, one planner for all.
  methods:
    random: recipes/random.yaml
    expert: recipes/expert.yaml
    oracle-expdist: recipes/oracle_expdist.yaml
    sna-expdist: recipes/sna_expdist.yaml
    dna-expdist: recipes/dna_expdist.yaml
    sna-transformed-expdist: recipes/sna_transformed_expdist.yaml
    cdna-expdist: recipes/cdna_expdist.yaml
    sna-general-expdist: recipes/sna_general_expdist.yaml
