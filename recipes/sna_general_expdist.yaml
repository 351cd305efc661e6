# general SNA (paper eq. 1, masks over past frames) + expected-distance cost
# Run: vmpc run recipes/sna_general_expdist.yaml   (add --set task.index=3, --set optimizer.samples=50, ...)
vmpc: 1
name: sna-general-expdist
description: general SNA (paper eq. 1, masks over past frames) + expected-distance cost
seed: 0
env:       {type: sawyer-push, image_size: 64}
predictor: {type: sna-general, checkpoint: checkpoints/sna-general-push64.pt}
cost:      {type: expected-distance}
sampler:   {type: hybrid-lift, lift_values: 4}
optimizer: {type: cem, iterations: 3, samples: 200, elites: 10}
mpc:       {horizon: 15, steps: 15}
task:      {suite: push-seen, index: 0}
# or an explicit task (the seed fixes the scene; pixels are (row, col) in the 64x64 reset image):
# task:    {seed: 1234, objects: [cube], designated: [[30, 22]], goals: [[30, 40]]}
