# Two SNAs as one predictor (`ensemble`: the mean of their pixel maps, so the expected-distance cost is the
# mean of the two models' costs): the shipped SNA and the same model trained on with its own planner's pushes
# (CHANGELOG.md). A plan only one of them believes in costs
# more than under that model alone. It plans no better than either SNA alone (CHANGELOG.md) and costs
# at least twice one SNA's seconds per step.
# Run: vmpc run recipes/sna_ensemble.yaml   (the planner is recipes/base/planner.yaml's, as for sna_expdist)
vmpc: 1
extends: recipes/sna_expdist.yaml
name: sna-ensemble
description: SNA ensemble (shipped + practice-trained) + expected-distance cost, warm-started CEM
predictor:
  type: ensemble
  checkpoints: [checkpoints/sna-push64.pt, checkpoints/training/sna-v2-practice/sna-push64.pt]
