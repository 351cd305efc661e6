# The random-actions baseline (Table 1, row 1): each step executes the first action of a sequence drawn from
# the sampler's initial distribution. No predictor, cost or optimizer.
# Run: vmpc run recipes/random.yaml
vmpc: 1
name: random
description: random actions from the hybrid-lift sampler's initial distribution (baseline)
seed: 0
env:       {type: sawyer-push, image_size: 64}
sampler:   {type: hybrid-lift, lift_values: 4}
mpc:       {horizon: 15, steps: 15, policy: random}
task:      {suite: push-seen, index: 0}
