# SNA + expected-distance cost, MPPI instead of CEM (same 3 x 200 evaluations); otherwise the planner of
# recipes/sna_expdist.yaml (warm start, 3 actions executed per plan, appearance tracking)
# Run: vmpc run recipes/sna_mppi.yaml   (add --set task.index=5, --set optimizer.samples=50, ...)
vmpc: 1
extends: recipes/sna_expdist.yaml
name: sna-mppi
description: SNA + expected-distance cost, MPPI instead of CEM (same 3 x 200 evaluations)
optimizer: {type: mppi, iterations: 3, samples: 200, warm_start: true}
# the task is the base's (push-seen/12); or an explicit task (the seed fixes the scene; pixels are (row, col)
# in the 64x64 reset image):
# task:    {seed: 3, objects: [cube], designated: [[22, 29]], goals: [[22, 44]]}
# (see a scene and where its objects are: vmpc scene RECIPE --seed 3 --objects cube)
