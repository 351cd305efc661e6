# The scripted pusher (a reference): each step, sawyer-push's expert reads the true object and end-effector
# positions, heads for the point behind the object (lifted over it when the way passes through it) and pushes
# it along the line to the goal. No predictor, cost or optimizer; it ignores obstacles.
# Run: vmpc run recipes/expert.yaml   (add --set task.index=3, --set task.suite=push-unseen, ...)
vmpc: 1
name: expert
description: the env's scripted true-state pusher (reference; no images, no model)
seed: 0
env:       {type: sawyer-push, image_size: 64}
sampler:   {type: hybrid-lift, lift_values: 4}
mpc:       {horizon: 15, steps: 15, policy: expert}
task:      {suite: push-seen, index: 0}
