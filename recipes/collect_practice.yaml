# Practice data: the shipped SNA planner pushes seen objects towards goals the env draws from each seed
# (env.practice_task: the push-* arrangement, on seeds apart from every benchmark suite's). Where the model is
# fooled, the simulator records what really happens; training on it beside the random data
# (recipes/train_sna_practice.yaml) teaches the model where its favourite plans go wrong.
# Run:    vmpc collect recipes/collect_practice.yaml [--episodes N] [--workers N] [--out DIR]
# Killed or interrupted? Run the same command again: it resumes (see docs/data.md).
vmpc: 1
name: collect-practice
description: the SNA planner's own pushes on practice tasks of the seen objects, for training
seed: 0
env: {type: sawyer-push, object_set: seen, num_objects: [1, 3], image_size: 64}
collect:
  episodes: 300
  steps: 20                 # frames: the predictor's 2 context frames, then 18 planned steps
  workers: 2
  out: data/practice-sna    # git-ignored
  episodes_per_shard: 10
  base_seed: 3000000        # clear of the random data's seeds (1,000,000 on)
  compression: gzip
  planner: recipes/sna_expdist.yaml
  planner_overrides: [optimizer.samples=100]  # the iCEM its data was collected with (100, 67, 44)
