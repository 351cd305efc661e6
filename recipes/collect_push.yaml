# Random pushing data for training the video predictors (the paper: 44,000 random 30-step trajectories).
# Scenes hold 1-3 of the seen objects (cube, block, cylinder, small-cube); the unseen ones stay out of training.
# Run:    vmpc collect recipes/collect_push.yaml [--episodes N] [--workers N] [--out DIR]
# Check:  vmpc data check data/push-seen
# Killed or interrupted? Run the same command again: it resumes (see docs/data.md).
vmpc: 1
name: collect-push
description: random pushing episodes of the seen objects, for training
seed: 0
env: {type: sawyer-push, object_set: seen, num_objects: [1, 3], image_size: 64}
collect:
  episodes: 5000            # seeds base_seed .. base_seed+4999; unstable episodes are dropped and counted
  steps: 30
  workers: 2
  executor: multiprocessing # or ray (pip install 'vmpc[ray]')
  out: data/push-seen       # git-ignored
  episodes_per_shard: 50
  base_seed: 1000000        # clear of the benchmark task seeds (100,000-780,000)
  compression: gzip
  policy:
    towards_object_prob: 0.5  # half of the moves head for (and past) a random object
    lift_prob: 0.15           # chance per move of a lift of 1-3 steps
