# The true-physics oracle + expected-distance cost: the cost and sampler of sna_expdist.yaml with the simulator
# itself as the predictor (privileged: every candidate is rolled out in MuJoCo), the ceiling a learned model is read
# against. A candidate is a real roll-out, 6-9 ms per step on one core (the candidates simulated side by
# side, bit for bit env.step), so this recipe searches with iCEM 30, 20, 13 (63 roll-outs a plan instead of
# the 128 predictions of sna_expdist.yaml), executes a whole repeated block (3 actions) per plan and predicts
# no further than the episode's end (15, 12, 9, 6, 3 steps): about 0.7 s per executed step with its 2 workers
# on a 2-core machine, a 20-task bench in under 4 minutes (docs/benchmarks.md, "The oracle"). On push-seen
# and push-unseen it succeeds on 19 and 19 of 20 (the CEM 3 x 60 it replaced: 19 and 20) and gets 97 and 96 %
# of that one's improvement (docs/results.md, "A shrinking horizon"). `--set 'optimizer={type: cem,
# iterations: 3, samples: 60, elites: 10}' --set mpc.shrink_horizon=false`: that one (3 times the roll-outs,
# every one 15 steps).
# Run: vmpc run recipes/oracle_expdist.yaml   (add --set task.index=3, --set predictor.workers=4, ...)
vmpc: 1
name: oracle-expdist
description: sim-oracle (true physics) + expected-distance cost, iCEM over (dx, dy, lift)
seed: 0
env:       {type: sawyer-push, image_size: 64}
predictor: {type: sim-oracle, sigma_px: 1.0, workers: 2}
cost:      {type: expected-distance}
sampler:   {type: hybrid-lift, lift_values: 4}
optimizer: {type: icem, iterations: 3, samples: 30, elites: 8, population_decay: 1.5, noise_beta: 2.0, warm_start: true}
mpc:       {horizon: 15, steps: 15, execute_steps: 3, shrink_horizon: true}
task:      {suite: push-seen, index: 0}
