# Table 1, unseen objects: 20 single-object pushes of objects absent from the training data, the arm
# starting within 15 cm of the object, behind it
# Run: vmpc bench recipes/bench/push-unseen.yaml [--episodes N] [--workers N]   (rerun to resume)
vmpc: 1
name: bench-push-unseen
description: "Table 1, unseen objects: 20 pushes of objects absent from the training data, the arm starting behind the object"
bench:
  suite: push-unseen
  out: runs/bench/push-unseen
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
