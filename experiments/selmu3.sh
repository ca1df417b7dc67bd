#!/usr/bin/env bash
# experiments/selmu3.sh: the μ-selected default on the test bags; the second seed and the ensembles.
#
# Produces: docs/results.md, "hapdata train --select-by mu", the table "On the test bags"
# (set1 and set2: selected by validation μ (the default); selected by validation MSE (the
# previous default); the published real_setN.h5): W/reports/selmu3-SET/summary.md and
# paired.csv. Then, as the original did (the closing note of issue 15's last stop: "selmu3.sh
# (test plans, seed 1, ensembles)"), the second μ-selected seed R/mu-s1-SET and the ensembles
# R/ensmu-SET of the two seeds that experiments/enstest.sh plans on the test bags (seed 1
# "chose epochs 17 and 10": printed at the end).
#
# RECONSTRUCTED from the documentation after the original scratch script (a file outside
# the repository) was lost: the commands below are the ones docs/results.md gives for this
# table, with its data, seeds and budgets; this script has not yet been re-run to the
# published numbers (only in smoke mode).
#
# The commands, for SET in set1 set2 (EP: the episodes, experiments/lib.sh):
#   runs/mu-s0-SET (experiments/selmu2.sh; trained here if missing) and runs/ft10s0-SET
#       (experiments/test10.sh; trained here if missing)
#   hapdata plan TEST_EPISODES -o test/SET/APPROACH --model MODEL --iterations 30000 --prediction-scale max --alpha 30 --seed 0
#       for fcn-mu-rrtstar (runs/mu-s0-SET), fcn-ft10-rrtstar (runs/ft10s0-SET),
#       published-rrtstar (../shared/data/published_models/real_SET.h5)
#   hapdata eval test/SET/fcn-mu-rrtstar test/SET/fcn-ft10-rrtstar test/SET/published-rrtstar -o reports/selmu3-SET --sets none --baseline published-rrtstar
#   hapdata train EP --split SET -o runs/mu-s1-SET --init-from pretrained:synthetic-paper-10k --epochs 40 --patience 8 --seed 1 \
#       --select-by mu --select-scale max --select-alpha 30 --select-iterations 30000 --test-split-part -
#   hapdata ensemble runs/mu-s0-SET runs/mu-s1-SET -o runs/ensmu-SET
#
# Time when the docs' numbers were measured: not recorded (a μ-selected training: 18-23
# epochs of 14-35 s on the shared cores, experiments/selmu2.sh).
#
# Usage (from the repository root, ../shared present):
#   experiments/selmu3.sh [WORK]            # full: outputs in WORK/full (WORK default experiments/work)
#   SMOKE=1 experiments/selmu3.sh [WORK]    # smoke: few bags, 1 epoch, 200-iteration plans
set -euo pipefail
WORK="${1:-${WORK:-}}"
source "$(dirname "$0")/lib.sh"
setup_episodes

for s in set1 set2; do
  mu "$s" 0
  ft10 "$s" 0
  plan_test "$s" fcn-mu-rrtstar "$R/mu-s0-$s"
  plan_test "$s" fcn-ft10-rrtstar "$R/ft10s0-$s"
  published "$s"
  hapdata eval "$T/$s"/{fcn-mu,fcn-ft10,published}-rrtstar -o "$REP/selmu3-$s" \
      --sets none --baseline published-rrtstar
done
for s in set1 set2; do
  mu "$s" 1
  hapdata ensemble "$R/mu-s0-$s" "$R/mu-s1-$s" -o "$R/ensmu-$s"
  run_summary "$R/mu-s1-$s"
done
