# SNA + the vmpc-example plugin's smooth-expected-distance cost (expected distance + penalties on a jerky
# predicted pixel path and on a smeared, uncertain map), CEM over (dx, dy, lift).
# Needs the example plugin:  .venv/bin/pip install -e plugins/vmpc-example
# Run: vmpc run recipes/example_smooth.yaml   (add --set cost.spread_weight=0.3, --set task.index=3, ...)
vmpc: 1
name: example-smooth
description: SNA + smooth-expected-distance (vmpc-example plugin), CEM over (dx, dy, lift)
seed: 0
env:       {type: sawyer-push, image_size: 64}
predictor: {type: sna, checkpoint: checkpoints/sna-push64.pt}
cost:      {type: smooth-expected-distance, smoothness_weight: 0.5, spread_weight: 0.1}
sampler:   {type: hybrid-lift, lift_values: 4}
optimizer: {type: cem, iterations: 3, samples: 200, elites: 10}
mpc:       {horizon: 15, steps: 15}
task:      {suite: push-seen, index: 0}
