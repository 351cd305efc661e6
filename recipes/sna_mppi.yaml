# SNA + expected-distance cost, MPPI instead of CEM (same 3 x 200 evaluations); otherwise the planner of
# recipes/sna_expdist.yaml (warm start, 3 actions executed per plan, appearance tracking)
# Run: vmpc run recipes/sna_mppi.yaml   (add --set task.index=3, --set optimizer.samples=50, ...)
vmpc: 1
name: sna-mppi
description: SNA + expected-distance cost, MPPI instead of CEM (same 3 x 200 evaluations)
seed: 0
env:       {type: sawyer-push, image_size: 64}
predictor: {type: sna, checkpoint: checkpoints/sna-push64.pt}
cost:      {type: expected-distance}
sampler:   {type: hybrid-lift, lift_values: 4}
optimizer: {type: mppi, iterations: 3, samples: 200, warm_start: true}
mpc:       {horizon: 15, steps: 15, execute_steps: 3, pixel_tracking: appearance}
task:      {suite: push-seen, index: 3}
# or an explicit task (the seed fixes the scene; pixels are (row, col) in the 64x64 reset image):
# task:    {seed: 3, objects: [cube], designated: [[22, 29]], goals: [[22, 44]]}
# (see a scene and where its objects are: vmpc scene RECIPE --seed 3 --objects cube)
