# CDNA (whole-image kernels) + expected-distance cost
# Run: vmpc run recipes/cdna_expdist.yaml   (add --set task.index=3, --set optimizer.samples=50, ...)
vmpc: 1
name: cdna-expdist
description: CDNA (whole-image kernels) + expected-distance cost
seed: 0
# checkpoints/cdna-push64.pt was trained on the first version of the scene (its metadata training.env):
# a nearer, wider camera, 7 cm steps and undamped objects on a high-friction table; plan in that world.
env:
  type: sawyer-push
  image_size: 64
  camera_pos_m: [0.40, 0.0, 1.42]
  camera_target_m: [-0.05, 0.0, 0.8]
  camera_fovy_deg: 40.0
  max_step_m: 0.07
  object_settle_s: null
  sliding_friction: 1.0
predictor: {type: cdna, checkpoint: checkpoints/cdna-push64.pt}
cost:      {type: expected-distance}
sampler:   {type: hybrid-lift, lift_values: 4, clip_m: 0.07, initial_std_m: 0.035}
optimizer: {type: cem, iterations: 3, samples: 200, elites: 10}
mpc:       {horizon: 15, steps: 15}
task:      {suite: push-seen, index: 0}
# or an explicit task (the seed fixes the scene; pixels are (row, col) in the 64x64 reset image):
# task:    {seed: 3, objects: [cube], designated: [[27, 29]], goals: [[27, 44]]}
# (see a scene and where its objects are: vmpc scene RECIPE --seed 3 --objects cube)
