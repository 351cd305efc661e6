# SNA + expected-distance cost with continuous (dx, dy) actions only (the lift ablation): recipes/sna_expdist.yaml
# with only the sampler changed, so the arm never lifts
# Run: vmpc run recipes/sna_continuous.yaml   (add --set task.index=5, --set optimizer.samples=50, ...)
vmpc: 1
extends: recipes/sna_expdist.yaml
name: sna-continuous
description: SNA + expected-distance cost with continuous (dx, dy) actions only (the lift ablation)
sampler:   {type: continuous}
# the task is the base's (push-seen/12); or an explicit task (the seed fixes the scene; pixels are (row, col)
# in the 64x64 reset image):
# task:    {seed: 3, objects: [cube], designated: [[22, 29]], goals: [[22, 44]]}
# (see a scene and where its objects are: vmpc scene RECIPE --seed 3 --objects cube)
