# general SNA (paper eq. 1, masks over past frames) + expected-distance cost: the planner of
# recipes/sna_expdist.yaml with this predictor
# Run: vmpc run recipes/sna_general_expdist.yaml   (add --set task.index=3, --set optimizer.samples=50, ...)
vmpc: 1
name: sna-general-expdist
description: general SNA (paper eq. 1, masks over past frames) + expected-distance cost, warm-started CEM over (dx, dy, lift)
seed: 0
env:       {type: sawyer-push, image_size: 64}
predictor: {type: sna-general, checkpoint: checkpoints/sna-general-push64.pt}
cost:      {type: expected-distance}
sampler:   {type: hybrid-lift, lift_values: 4}
# warm start, 3 actions executed per plan and appearance tracking as in recipes/sna_expdist.yaml
# (`--set optimizer.warm_start=false --set mpc.execute_steps=1 --set mpc.pixel_tracking=model`: the paper's)
optimizer: {type: cem, iterations: 3, samples: 200, elites: 10, warm_start: true}
mpc:       {horizon: 15, steps: 15, execute_steps: 3, pixel_tracking: appearance}
task:      {suite: push-seen, index: 3}
# or an explicit task (the seed fixes the scene; pixels are (row, col) in the 64x64 reset image):
# task:    {seed: 3, objects: [cube], designated: [[22, 29]], goals: [[22, 44]]}
# (see a scene and where its objects are: vmpc scene RECIPE --seed 3 --objects cube)
