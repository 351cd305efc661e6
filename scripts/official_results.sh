#!/usr/bin/env bash
# Rebuild the reference ladder of docs/results.md on the push suites: random and the scripted expert, the
# true-physics oracle, the shipped SNA, then its probes. Resumable: every bench keeps its finished episodes,
# so rerun after a stop. Each step's output folder is printed; docs/results.md quotes the committed copies
# under docs/results/v2/ (whose oracle reference is the CEM 3 x 60 recipe before; this runs the shipped one).
#   bash scripts/official_results.sh                       # everything (the oracle and the SNA about 4 min a suite each)
#   STEPS="refs sna" bash scripts/official_results.sh      # only some steps
#   SUITES=push-unseen ORACLE_TASKS=8 bash scripts/official_results.sh
set -euo pipefail
cd "$(dirname "$0")/.."
export MUJOCO_GL=${MUJOCO_GL:-egl}
VMPC=${VMPC:-.venv/bin/vmpc}
OUT=${OUT:-runs/official}
SUITES=${SUITES:-"push-seen push-unseen"}
STEPS=${STEPS:-"refs oracle sna probes"}
ORACLE_TASKS=${ORACLE_TASKS:-20}  # the oracle's episodes take about 20 s each on one core
CKPT=${CKPT:-checkpoints/sna-push64.pt}

for step in $STEPS; do
  for suite in $SUITES; do
    dir="$OUT/$suite"
    case $step in
      refs) $VMPC bench "recipes/bench/$suite.yaml" --set "bench.out=$dir/refs" \
              --set 'bench.methods={random: recipes/random.yaml, expert: recipes/expert.yaml}' ;;
      oracle) $VMPC bench "recipes/bench/$suite.yaml" --episodes "$ORACLE_TASKS" --set "bench.out=$dir/oracle" \
                --set 'bench.methods={oracle-expdist: recipes/oracle_expdist.yaml}' ;;
      sna) $VMPC bench "recipes/bench/$suite.yaml" --set "bench.out=$dir/sna" \
             --set "bench.methods={sna-expdist: {recipe: recipes/sna_expdist.yaml, overrides: [predictor.checkpoint=$CKPT]}}" ;;
      probes) ;;  # once, below
      *) echo "unknown step '$step' (refs, oracle, sna, probes)" >&2; exit 2 ;;
    esac
    [ "$step" = probes ] || echo "$step $suite -> $dir/$step"
  done
  if [ "$step" = probes ]; then
    $VMPC probe follow "$CKPT" --episodes 8 --threads 2 --out "$OUT/probes"
    $VMPC probe follow "$CKPT" --episodes 8 --threads 2 --object-set unseen --out "$OUT/probes/unseen"
    $VMPC probe stays-put "$CKPT" --episodes 4 --threads 2 --out "$OUT/probes"
    echo "probes -> $OUT/probes"
  fi
done
