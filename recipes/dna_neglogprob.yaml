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
optimizer: {type: cem, iterations: 3, samples: 200, elites: 10}
mpc:       {horizon: 15, steps: 15}
task:      {suite: push-seen, index: 0}
# or an explicit task (the seed fixes the scene; pixels are (row, col) in the 64x64 reset image):
# task:    {seed: 1234, objects: [cube], designated: [[30, 22]], goals: [[30, 40]]}
