# SNA + expected-distance cost (paper eq. 3), CEM over (dx, dy, lift) - the paper's method
# Run: vmpc run recipes/sna_expdist.yaml   (add --set task.index=3, --set optimizer.samples=50, ...)
vmpc: 1
name: sna-expdist
description: SNA + expected-distance cost (paper eq. 3), CEM over (dx, dy, lift) - the paper's method
seed: 0
env:       {type: sawyer-push, image_size: 64}
predictor: {type: sna, checkpoint: checkpoints/sna-push64.pt}
cost:      {type: expected-distance}
sampler:   {type: hybrid-lift, lift_values: 4}
optimizer: {type: cem, iterations: 3, samples: 200, elites: 10}
mpc:       {horizon: 15, steps: 15}
task:      {suite: push-seen, index: 0}
# or an explicit task (the seed fixes the scene; pixels are (row, col) in the 64x64 reset image):
# task:    {seed: 3, objects: [cube], designated: [[22, 29]], goals: [[22, 44]]}
# (see a scene and where its objects are: vmpc scene RECIPE --seed 3 --objects cube)
