# The true-physics oracle + expected-distance cost: the planner of sna_expdist.yaml with the simulator itself
# as its predictor (privileged: every candidate is rolled out in MuJoCo), the ceiling a learned model is read
# against. A candidate is a real 15-step roll-out, 0.2-0.4 s of CPU (an OSC controller computed in Python
# at every 4 ms physics step), so this recipe plans with 60 samples x 3 iterations instead of 200 x 3 and
# executes a whole repeated block (3 actions) per plan: with the lean control step, 15-30 s per plan in a
# 2-worker bench on the 2-core machine, 5-10 s per executed step (docs/benchmarks.md has the measured times).
# Run: vmpc run recipes/oracle_expdist.yaml   (add --set task.index=3, --set predictor.workers=4, ...)
vmpc: 1
name: oracle-expdist
description: sim-oracle (true physics) + expected-distance cost, CEM over (dx, dy, lift)
seed: 0
env:       {type: sawyer-push, image_size: 64}
predictor: {type: sim-oracle, sigma_px: 1.0, workers: 2}
cost:      {type: expected-distance}
sampler:   {type: hybrid-lift, lift_values: 4}
optimizer: {type: cem, iterations: 3, samples: 60, elites: 10}
mpc:       {horizon: 15, steps: 15, execute_steps: 3}
task:      {suite: push-seen, index: 0}
