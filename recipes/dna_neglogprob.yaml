# DNA + the prior work's negative log-probability cost (Table 1, row 2): recipes/dna_expdist.yaml with
# only the cost changed
# Run: vmpc run recipes/dna_neglogprob.yaml   (add --set task.index=5, --set optimizer.samples=50, ...)
vmpc: 1
extends: recipes/dna_expdist.yaml
name: dna-neglogprob
description: DNA + the prior work's negative log-probability cost (Table 1, row 2)
cost:      {type: neg-log-prob}
# the task is the base's (push-seen/12); or an explicit task (the seed fixes the scene; pixels are (row, col)
# in the 64x64 reset image):
# task:    {seed: 3, objects: [cube], designated: [[22, 29]], goals: [[22, 44]]}
# (see a scene and where its objects are: vmpc scene RECIPE --seed 3 --objects cube)
