# vmpc train recipes/train_sna.yaml --resume --iterations 12500 --out runs/train-sna-varied --set train.lr=0.00025 --set train.mix_data=data/push-varied --set train.mix_share=0.4 --set train.threads=2 --set train.num_workers=0 --set train.checkpoint_every=100 --set train.val_every=500 --set predictor.autocast=none --set train.output=runs/train-sna-varied/sna-push64.pt
vmpc: 1
name: train-sna
description: train sna on the seen-objects pushing data
seed: 0
device: auto
predictor:
  type: sna
  size: compact
  widths:
  - 16
  - 32
  - 16
  kernel_size: 3
  dna_kernel: 5
  dna_dilation: 2
  num_masks: 2
  lstm_stride: 4
  head_stride: 2
  image_size: 64
  action_dim: 3
  state_dim: 3
  context_frames: 2
  layer_norm: true
  autocast: none
  device: auto
  inference_chunk: 50
  compile: true
  checkpoint: null
train:
  data: /work/main/data/push-seen
  iterations: 12500
  batch_size: 32
  lr: 0.00025
  sequence_length: 15
  sampling_k: 900.0
  sampling_reference_iterations: 66000
  state_loss_weight: 0.0001
  pixel_loss_weight: 0.005
  hue_augment: 0.5
  mix_data: /work/main/data/push-varied
  mix_share: 0.4
  val_fraction: 0.05
  val_windows: 256
  val_every: 500
  num_workers: 0
  threads: 2
  checkpoint_every: 100
  log_every: 50
  gif_every: 2000
  bf16: false
  init_from: null
  output: /work/main/runs/train-sna-varied/sna-push64.pt
