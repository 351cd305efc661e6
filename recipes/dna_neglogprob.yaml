# DNA + the prior work's negative log-probability cost (Table 1, row 2)
# Run: vmpc run recipes/dna_neglogprob.yaml   (add --set task.index=3, --set optimizer.samples=50, ...)
vmpc: 1
name: dna-neglogprob
description: DNA + the prior work's negative log-probability cost (Table 1, row 2)
seed: 0
env:       {type: sawyer-push, image_size: 64}
predictor: {type: dna, checkpoint: checkpoints/dna-push64.pt}
cost:      {type: neg-log-prob}
sampler:   {type: hybrid-lift, lift_values: 4}
# the planner of recipes/dna_expdist.yaml; only the cost differs
optimizer: {type: cem, iterations: 3, samples: 200, elites: 10, warm_start: true}
mpc:       {horizon: 15, steps: 15, execute_steps: 3, pixel_tracking: appearance}
task:      {suite: push-seen, index: 3}
# or an explicit task (the seed fixes the scene; pixels are (row, col) in the 64x64 reset image):
# task:    {seed: 3, objects: [cube], designated: [[22, 29]], goals: [[22, 44]]}
# (see a scene and where its objects are: vmpc scene RECIPE --seed 3 --objects cube)
