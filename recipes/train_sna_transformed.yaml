# Train the SNA with the context frame moved by its own predicted kernel.
# Run:     vmpc train recipes/train_sna_transformed.yaml [--data DIR] [--iterations N] [--out DIR] [--set train.batch_size=16]
# Resume:  vmpc train recipes/train_sna_transformed.yaml --resume [--out RUN_DIR]      (a killed run continues where it stopped)
# 2 GPUs:  torchrun --nproc_per_node=2 -m vmpc.cli.main train recipes/train_sna_transformed.yaml
# The data comes from: vmpc collect recipes/collect_push.yaml  (see docs/training.md)
vmpc: 1
name: train-sna-transformed
description: train sna-transformed on the seen-objects pushing data
seed: 0
device: auto                  # cuda when available, else cpu
predictor: {type: sna-transformed, size: compact, image_size: 64}
train:
  data: data/push-seen
  iterations: 66000           # the paper's; on a 2-core CPU pass --iterations (see docs/training.md)
  batch_size: 32              # summed over all torchrun processes
  lr: 0.001                   # Adam
  sequence_length: 15         # windows randomly shifted within the 30-step episodes
  sampling_k: 900             # scheduled sampling, P(ground truth) = k / (k + exp(i / k)) (Finn 2016)
  sampling_reference_iterations: 66000   # shorter runs get a proportionally faster schedule
  state_loss_weight: 0.0001
  pixel_loss_weight: 0.005     # move each object's one-hot map with it (0: the paper's image loss only)
  hue_augment: 0.5            # recolour half the windows by a random hue rotation (0: none, the paper)
  # init_from: checkpoints/sna-push64.pt   # start from the SNA's trunk (how the shipped checkpoint was trained)
  val_fraction: 0.05
  val_windows: 256
  val_every: 1000
  num_workers: 1
  checkpoint_every: 500       # resumable state in the run folder (a crash loses at most this many)
  log_every: 50
  gif_every: 2000
