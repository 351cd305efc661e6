# CDNA (whole-image kernels) + expected-distance cost: the SNA's planner with this predictor
# Run: vmpc run recipes/cdna_expdist.yaml   (add --set task.index=5, --set optimizer.samples=50, ...)
# The planner (env, cost, sampler, warm-started CEM, 3 actions per plan, appearance tracking, the task) is
# recipes/base/planner.yaml's; a section written here replaces its whole (`--set` changes one option).
# (`--set optimizer.warm_start=false --set mpc.execute_steps=1 --set mpc.pixel_tracking=model`: the paper's)
vmpc: 1
extends: recipes/base/planner.yaml
name: cdna-expdist
description: CDNA (whole-image kernels) + expected-distance cost, warm-started CEM over (dx, dy, lift)
predictor: {type: cdna, checkpoint: checkpoints/cdna-push64.pt}
# the task is the base's (push-seen/12); or an explicit task (the seed fixes the scene; pixels are (row, col)
# in the 64x64 reset image):
# task:    {seed: 3, objects: [cube], designated: [[22, 29]], goals: [[22, 44]]}
# (see a scene and where its objects are: vmpc scene RECIPE --seed 3 --objects cube)
