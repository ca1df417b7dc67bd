#!/usr/bin/env bash
# experiments/enstest.sh: the ensemble of two μ-selected seeds on the test bags.
#
# Produces: docs/results.md, "hapdata train --select-by mu", the table "Two seeds, each
# selected by validation μ, averaged" (set1 and set2: grid MSE, μ mean ± SE, median,
# μ > 0.6 m, paired against the published network): W/reports/enstest-SET/summary.md and
# paired.csv.
#
# RECONSTRUCTED from the documentation after the original scratch script (a file outside
# the repository) was lost: the commands below are the ones docs/results.md gives for this
# table, with its data, seeds and budgets; this script has not yet been re-run to the
# published numbers (only in smoke mode).
#
# The commands, for SET in set1 set2 (EP: the episodes, experiments/lib.sh):
#   runs/mu-s0-SET and runs/mu-s1-SET: seeds 0 and 1 of the μ-selected fine-tuning
#       (experiments/selmu2.sh, selmu3.sh; trained here if missing):
#       hapdata train EP --split SET -o runs/mu-sN-SET --init-from pretrained:synthetic-paper-10k --epochs 40 --patience 8 --seed N \
#           --select-by mu --select-scale max --select-alpha 30 --select-iterations 30000 --test-split-part -
#   hapdata ensemble runs/mu-s0-SET runs/mu-s1-SET -o runs/ensmu-SET
#   hapdata plan TEST_EPISODES -o test/SET/APPROACH --model MODEL --iterations 30000 --prediction-scale max --alpha 30 --seed 0
#       for ensmu-rrtstar (runs/ensmu-SET), published-rrtstar (../shared/data/published_models/real_SET.h5)
#   hapdata eval test/SET/ensmu-rrtstar test/SET/published-rrtstar -o reports/enstest-SET --sets none --baseline published-rrtstar
#
# Time when the docs' numbers were measured: not recorded.
#
# Usage (from the repository root, ../shared present):
#   experiments/enstest.sh [WORK]            # full: outputs in WORK/full (WORK default experiments/work)
#   SMOKE=1 experiments/enstest.sh [WORK]    # smoke: few bags, 1 epoch, 200-iteration plans
set -euo pipefail
WORK="${1:-${WORK:-}}"
source "$(dirname "$0")/lib.sh"
setup_episodes

for s in set1 set2; do
  mu "$s" 0
  mu "$s" 1
  hapdata ensemble "$R/mu-s0-$s" "$R/mu-s1-$s" -o "$R/ensmu-$s"
  plan_test "$s" ensmu-rrtstar "$R/ensmu-$s"
  published "$s"
  hapdata eval "$T/$s"/{ensmu,published}-rrtstar -o "$REP/enstest-$s" \
      --sets none --baseline published-rrtstar
done
