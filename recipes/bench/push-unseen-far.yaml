# The paper's scale, unseen objects: 20 single-object pushes 20-35 px long (25 px on average), the arm wherever
# the scene's layout puts it; 48 steps an episode, what the scripted pusher needs (docs/envs.md)
# Run: vmpc bench recipes/bench/push-unseen-far.yaml [--episodes N] [--workers N]   (rerun to resume)
vmpc: 1
name: bench-push-unseen-far
description: "The paper's scale, unseen objects: 20 pushes of 20-35 px, the arm anywhere, 48 steps"
bench:
  suite: push-unseen-far
  out: runs/bench/push-unseen-far
  workers: 2
  overrides: [mpc.steps=48]
  methods:
    random: recipes/random.yaml
    expert: recipes/expert.yaml
    oracle-expdist: recipes/oracle_expdist.yaml
    sna-expdist: recipes/sna_expdist.yaml
    sna-approach: recipes/sna_approach.yaml
