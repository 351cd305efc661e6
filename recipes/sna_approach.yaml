# The SNA planner of sna_expdist.yaml with the approach term beside the paper's cost: the plan is also scored
# by how close it takes the end-effector to the pushing point behind the designated pixel, so that an arm
# that starts far from the object has a reason to go there (docs/components.md#approach).
# Run: vmpc run recipes/sna_approach.yaml --set 'task={suite: push-seen-far, index: 0}' --set mpc.steps=48
vmpc: 1
extends: recipes/base/planner.yaml
name: sna-approach
description: SNA + expected distance + approach term (weight 2), iCEM over (dx, dy, lift)
predictor: {type: sna, checkpoint: checkpoints/sna-push64.pt}
cost:
  type: weighted-sum
  terms:
    - {type: expected-distance}
    - {type: approach, weight: 2.0, behind_px: 4.0}
