# SNA + expected-distance cost (paper eq. 3), CEM over (dx, dy, lift): the paper's method, warm-started
# Run: vmpc run recipes/sna_expdist.yaml   (add --set task.index=3, --set optimizer.samples=50, ...)
vmpc: 1
name: sna-expdist
description: SNA + expected-distance cost (paper eq. 3), warm-started CEM over (dx, dy, lift)
seed: 0
env:       {type: sawyer-push, image_size: 64}
predictor: {type: sna, checkpoint: checkpoints/sna-push64.pt}
cost:      {type: expected-distance}
sampler:   {type: hybrid-lift, lift_values: 4}
# warm_start: each replanning starts around the rest of the previous plan (the paper starts afresh:
# `--set optimizer.warm_start=false`); on push-seen-anywhere 00-07 as good or better (docs/results.md)
optimizer: {type: cem, iterations: 3, samples: 200, elites: 10, warm_start: true}
# 3 actions of each plan run before replanning (the paper replans after every action): as good or better on
# push-seen-anywhere 00-03 and a third of the planning per step (docs/results.md).
# `--set mpc.execute_steps=1`: the paper's.
# pixel_tracking: appearance corrects the carried designated-pixel map with the camera between replannings
# (the paper carries the model's map: `--set mpc.pixel_tracking=model`); on push-seen and push-unseen, with
# two planner seeds each, it ends closer in all four runs (docs/results.md).
mpc:       {horizon: 15, steps: 15, execute_steps: 3, pixel_tracking: appearance}
# push-seen/03: 15.00 -> 1.14 px with this recipe (seed 0); docs/results.md has all forty push tasks
task:      {suite: push-seen, index: 3}
# or an explicit task (the seed fixes the scene; pixels are (row, col) in the 64x64 reset image):
# task:    {seed: 3, objects: [cube], designated: [[22, 29]], goals: [[22, 44]]}
# (see a scene and where its objects are: vmpc scene RECIPE --seed 3 --objects cube)
