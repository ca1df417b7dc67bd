#!/usr/bin/env bash
# experiments/test10.sh: the longer pretraining on the test bags.
#
# Produces: docs/results.md, "Longer pretraining: pretrained:synthetic-paper-10k", the table
# "On the test bags" (set1 and set2: fine-tuned from synthetic-paper-10k, seed 0 (the
# default); the ensemble of two fine-tuned seeds; fine-tuned from the 2-epoch weights
# (before); the published real_setN.h5). Grid MSE, μ mean ± SE, median, μ > 0.6 m and the
# paired column are in each set's report (W/reports/test10-SET/summary.md, paired.csv).
#
# RECONSTRUCTED from the documentation after the original scratch script (a file outside
# the repository) was lost: the commands below are the ones docs/results.md gives for this
# table, with its data, seeds and budgets; this script has not yet been re-run to the
# published numbers (only in smoke mode).
#
# The commands, for SET in set1 set2 (EP: the episodes, experiments/lib.sh):
#   hapdata train EP --split SET -o runs/ft10s0-SET --init-from pretrained:synthetic-paper-10k --epochs 40 --patience 8 --seed 0
#   hapdata train EP --split SET -o runs/ft10s1-SET --init-from pretrained:synthetic-paper-10k --epochs 40 --patience 8 --seed 1
#   hapdata ensemble runs/ft10s0-SET runs/ft10s1-SET -o runs/ens10-SET
#   hapdata train EP --split SET -o runs/ft-SET --init-from pretrained:synthetic-paper --epochs 40 --patience 8 --seed 0
#   hapdata plan TEST_EPISODES -o test/SET/APPROACH --model MODEL --iterations 30000 --prediction-scale max --alpha 30 --seed 0
#       for fcn-ft10-rrtstar (runs/ft10s0-SET), ens10-rrtstar (runs/ens10-SET),
#       fcn-ft-rrtstar (runs/ft-SET), published-rrtstar (../shared/data/published_models/real_SET.h5)
#   hapdata eval test/SET/{fcn-ft10,ens10,fcn-ft,published}-rrtstar -o reports/test10-SET --sets none --baseline published-rrtstar
#
# Time when the docs' numbers were measured (docs/results.md): fine-tuning about 10 s an
# epoch on quiet cores, best epochs 4 and 4 (so 12 epochs a run, patience 8); the plans'
# and the whole script's wall time were not recorded.
#
# Usage (from the repository root, ../shared present):
#   experiments/test10.sh [WORK]            # full: outputs in WORK/full (WORK default experiments/work)
#   SMOKE=1 experiments/test10.sh [WORK]    # smoke: few bags, 1 epoch, 200-iteration plans
set -euo pipefail
WORK="${1:-${WORK:-}}"
source "$(dirname "$0")/lib.sh"
setup_episodes

for s in set1 set2; do
  ft10 "$s" 0
  ft10 "$s" 1
  hapdata ensemble "$R/ft10s0-$s" "$R/ft10s1-$s" -o "$R/ens10-$s"
  run="$R/ft-$s"
  hapdata train "$EP" --split "$s" -o "$run" --init-from pretrained:synthetic-paper \
      --epochs "$FT_EPOCHS" --patience 8 --seed 0 $(resume "$run")

  plan_test "$s" fcn-ft10-rrtstar "$R/ft10s0-$s"
  plan_test "$s" ens10-rrtstar "$R/ens10-$s"
  plan_test "$s" fcn-ft-rrtstar "$R/ft-$s"
  published "$s"
  hapdata eval "$T/$s"/{fcn-ft10,ens10,fcn-ft,published}-rrtstar -o "$REP/test10-$s" \
      --sets none --baseline published-rrtstar
done
