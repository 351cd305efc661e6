# The planner every shipped learned-model recipe uses: expected-distance cost, iCEM over
# (dx, dy, lift), 3 actions executed per plan, the designated pixel tracked by appearance. A recipe takes it
# with `extends: recipes/base/planner.yaml` and adds its `predictor:`; any section it writes replaces the one here.
vmpc: 1
seed: 0
env:       {type: sawyer-push, image_size: 64}
cost:      {type: expected-distance}
sampler:   {type: hybrid-lift, lift_values: 4}
# iCEM: coloured noise, a shrinking population (60, 40, 27) and kept elites: 128 predictions per plan
# against the paper's CEM 3 x 200 (600) and the 100, 67, 44 it shipped with before (212), the same share of the
# oracle's improvement over four planner seeds on push-seen and push-unseen (docs/results.md, "iCEM: a fifth
# of the candidates"). Each replanning starts around the rest of the previous plan.
# The paper's CEM: `--set 'optimizer={type: cem, iterations: 3, samples: 200, elites: 10}'`
optimizer: {type: icem, iterations: 3, samples: 60, elites: 10, population_decay: 1.5, noise_beta: 2.0, warm_start: true}
# 3 actions of each plan run before replanning (the paper replans after every action): as good or better on
# push-seen-anywhere 00-03 and a third of the planning per step (CHANGELOG.md).
# `--set mpc.execute_steps=1`: the paper's.
# pixel_tracking: appearance corrects the carried designated-pixel map with the camera between replannings
# (the paper carries the model's map: `--set mpc.pixel_tracking=model`); on push-seen and push-unseen, with
# two planner seeds each, it ends closer in all four runs (CHANGELOG.md).
mpc:       {horizon: 15, steps: 15, execute_steps: 3, pixel_tracking: appearance}
task:      {suite: push-seen, index: 12}
