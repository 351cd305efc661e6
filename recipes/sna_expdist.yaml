# SNA + expected-distance cost (paper eq. 3), CEM over (dx, dy, lift): the paper's method, warm-started
# Run: vmpc run recipes/sna_expdist.yaml   (add --set task.index=5, --set optimizer.samples=50, ...)
# The planner (env, cost, sampler, warm-started CEM, 3 actions per plan, appearance tracking, the task) is
# recipes/base/planner.yaml's; a section written here replaces its whole (`--set` changes one option).
# (`--set optimizer.warm_start=false --set mpc.execute_steps=1 --set mpc.pixel_tracking=model`: the paper's)
vmpc: 1
extends: recipes/base/planner.yaml
name: sna-expdist
description: SNA + expected-distance cost (paper eq. 3), iCEM over (dx, dy, lift)
predictor: {type: sna, checkpoint: checkpoints/sna-push64.pt}
# push-seen/12: 11.70 -> 2.07 px with this recipe (seed 0, `make run`); docs/results.md has all forty push tasks
# the task is the base's (push-seen/12); or an explicit task (the seed fixes the scene; pixels are (row, col)
# in the 64x64 reset image):
# task:    {seed: 3, objects: [cube], designated: [[22, 29]], goals: [[22, 44]]}
# (see a scene and where its objects are: vmpc scene RECIPE --seed 3 --objects cube)
