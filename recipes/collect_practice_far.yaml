# Practice data at the paper's scale: the SNA planner with the approach term pushes seen objects from wherever
# the arm starts towards goals 20-35 px away (env.practice_task kind push-far: the push-*-far suites'
# arrangement, on seeds apart from every suite's). The model sees what really happens where its favourite
# plans go wrong on the way to the object and during the long push; train on it beside the random data
# (train.mix_data, docs/training.md).
# Run:    vmpc collect recipes/collect_practice_far.yaml [--episodes N] [--workers N] [--out DIR]
# Killed or interrupted? Run the same command again: it resumes (see docs/data.md).
vmpc: 1
name: collect-practice-far
description: the approach planner's own far pushes of the seen objects, for training
seed: 0
env: {type: sawyer-push, object_set: seen, num_objects: [1, 3], image_size: 64}
collect:
  episodes: 200
  steps: 30                 # frames: the predictor's 2 context frames, then 28 planned steps
  workers: 2
  out: data/practice-far    # git-ignored
  episodes_per_shard: 10
  base_seed: 3100000        # clear of the random data's seeds and of recipes/collect_practice.yaml's
  compression: gzip
  planner: recipes/sna_approach.yaml
  practice: push-far
