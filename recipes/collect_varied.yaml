# Random pushing data of the varied training objects (other sizes and proportions of the seen set's boxes and
# cylinders; plugins/vmpc_envs/objects.py), to mix into training beside data/push-seen (`train.mix_data`).
# The same policy, steps and physics as recipes/collect_push.yaml; only the objects differ. The unseen objects
# (ball, capsule, disk, long box) stay out of it.
# Run:    vmpc collect recipes/collect_varied.yaml [--episodes N] [--workers N] [--out DIR]
# Killed or interrupted? Run the same command again: it resumes (see docs/data.md).
vmpc: 1
seed: 0
name: collect-varied
description: random pushing episodes of the varied training objects, to mix into training
env: {type: sawyer-push, object_set: varied, num_objects: [1, 3], image_size: 64}
collect:
  episodes: 1000
  steps: 30
  workers: 2
  executor: multiprocessing
  out: data/push-varied     # git-ignored
  episodes_per_shard: 50
  base_seed: 5000000        # clear of the random data's (1,000,000 on) and the practice data's (3,000,000 on)
  compression: gzip
  policy:
    towards_object_prob: 0.5
    lift_prob: 0.15
