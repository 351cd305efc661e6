# The true-physics oracle + expected-distance cost: the planner of sna_expdist.yaml with the simulator itself
# as its predictor (privileged: every candidate is rolled out in MuJoCo), the ceiling a learned model is read
# against. A candidate is a real 15-step roll-out, 90-135 ms of one core (the candidates simulated side by
# side, bit for bit env.step), so this recipe plans with 60 samples x 3 iterations instead of 200 x 3 and
# executes a whole repeated block (3 actions) per plan: 9-12 s per plan, 3-4 s per executed step with its 2
# workers on a 2-core machine (docs/benchmarks.md, "The oracle"). iCEM 30 plans three times faster and less
# precisely (18 and 19 of 20 against 19 and 20 on push-seen and push-unseen; CHANGELOG.md).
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
