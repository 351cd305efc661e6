#!/usr/bin/env bash
# Rebuild docs/results/: the probes, then every benchmark suite (resumable: rerun after a stop and finished
# episodes are kept). Task counts per suite come from the environment, default: what fitted one 2-core CPU
# session (see docs/results.md); TASKS_PUSH=20 TASKS_UNSEEN=20 run the whole Table 1 suites.
#   bash scripts/official_results.sh            # everything, ~1 h on 2 idle cores
#   SUITES="stationary-seen" bash scripts/official_results.sh
set -euo pipefail
cd "$(dirname "$0")/.."
export MUJOCO_GL=${MUJOCO_GL:-egl}
VMPC=${VMPC:-.venv/bin/vmpc}
TASKS_PUSH=${TASKS_PUSH:-8}
TASKS_UNSEEN=${TASKS_UNSEEN:-4}
SUITES=${SUITES:-"probes stationary-seen push-seen lift-over stationary-unseen push-unseen"}
CKPTS="checkpoints/dna-push64.pt checkpoints/sna-push64.pt"

for suite in $SUITES; do
  case $suite in
    probes)
      $VMPC probe follow $CKPTS --episodes 8 --out docs/results/follow
      $VMPC probe occlusion $CKPTS --episodes 8 --out docs/results/occlusion ;;
    push-seen) $VMPC bench recipes/bench/push-seen-anywhere.yaml --episodes "$TASKS_PUSH" --out docs/results/push-seen ;;
    push-unseen) $VMPC bench recipes/bench/push-unseen-anywhere.yaml --episodes "$TASKS_UNSEEN" --out docs/results/push-unseen ;;
    *) $VMPC bench "recipes/bench/$suite.yaml" --out "docs/results/$suite" ;;
  esac
done
