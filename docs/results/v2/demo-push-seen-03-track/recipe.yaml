# vmpc run recipes/sna_expdist.yaml --out runs/demo-track
vmpc: 1
name: sna-expdist
description: SNA + expected-distance cost (paper eq. 3), warm-started CEM over (dx,
  dy, lift)
seed: 0
env:
  type: sawyer-push
  image_size: 64
  objects: null
  object_set: seen
  num_objects:
  - 1
  - 3
  max_step_m: 0.035
  lift_values: 4
  workspace_xy:
  - - -0.15
    - 0.15
  - - -0.17
    - 0.17
  push_height_m: 0.03
  lift_height_m: 0.12
  object_settle_s: 0.05
  sliding_friction: 0.5
  control_period_s: 0.2
  sim_timestep_s: 0.004
  controller_kp: 1500.0
  camera_pos_m:
  - 0.9
  - 0.0
  - 1.9
  camera_target_m:
  - 0.0
  - 0.0
  - 0.8
  camera_fovy_deg: 22.0
predictor:
  type: sna
  checkpoint: /work/main/checkpoints/sna-push64.pt
cost:
  type: expected-distance
  final_step_weight: 0.0
sampler:
  type: hybrid-lift
  initial_std_m: 0.03
  clip_m: 0.035
  repeat: 3
  lift_values: 4
  initial_lift_mean: 0.0
  initial_lift_std: 1.0
optimizer:
  type: cem
  iterations: 3
  samples: 200
  jitter: 1.0e-06
  warm_start: true
  elites: 10
mpc:
  horizon: 15
  steps: 15
  policy: plan
  execute_steps: 3
  pixel_tracking: appearance
  context: zero-actions
  exploitation_gap: null
task:
  suite: push-seen
  index: 3
  seed: null
  designated: null
  goals: null
  objects: null
  name: null
