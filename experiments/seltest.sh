#!/usr/bin/env bash
# experiments/seltest.sh SET1_EPOCH SET2_EPOCH: the epochs chosen by validation μ, on the test bags.
#
# Produces: docs/results.md, "Choosing the checkpoint by validation μ: first by a script",
# the second table ("Test (once, after the choice; experiments/seltest.sh 10 12)": set1
# epoch 10 and set2 epoch 12 by validation μ; epoch 4, the default's choice by validation MSE;
# the published network is the paired column's baseline). Each set's numbers are in
# W/reports/seltest-SET/summary.md and paired.csv.
#
# RECONSTRUCTED from the documentation after the original scratch script (a file outside
# the repository) was lost: the commands below are the ones docs/results.md describes for
# this table, with its data, seeds and budgets; this script has not yet been re-run to the
# published numbers (only in smoke mode).
#
# The commands, for SET in set1 set2 with E its epoch argument (EP: the episodes,
# experiments/lib.sh):
#   runs/sel-SET-eE: epoch E's weights of the fine-tuning experiments/selmu.sh trains epoch by
#       epoch (trained here up to E if selmu.sh has not run)
#   runs/ft10s0-SET: the default fine-tuning (checkpoint by validation MSE), as experiments/test10.sh:
#       hapdata train EP --split SET -o runs/ft10s0-SET --init-from pretrained:synthetic-paper-10k --epochs 40 --patience 8 --seed 0
#   hapdata plan TEST_EPISODES -o test/SET/APPROACH --model MODEL --iterations 30000 --prediction-scale max --alpha 30 --seed 0
#       for fcn-sel-eE-rrtstar (runs/sel-SET-eE), fcn-ft10-rrtstar (runs/ft10s0-SET),
#       published-rrtstar (../shared/data/published_models/real_SET.h5)
#   hapdata eval test/SET/{fcn-sel-eE,fcn-ft10,published}-rrtstar -o reports/seltest-SET --sets none --baseline published-rrtstar
#
# Time when the docs' numbers were measured: not recorded.
#
# Usage (from the repository root, ../shared present; WORK from the environment):
#   experiments/seltest.sh 10 12                   # full: outputs in $WORK/full (default experiments/work)
#   SMOKE=1 experiments/seltest.sh 10 12           # smoke: few bags, 200-iteration plans; an epoch
#                                                  # past the smoke budget (2) is taken as the last one
set -euo pipefail
if [ $# -ne 2 ]; then echo "usage: experiments/seltest.sh SET1_EPOCH SET2_EPOCH" >&2; exit 2; fi
declare -A epoch=([set1]="$1" [set2]="$2")
source "$(dirname "$0")/lib.sh"
setup_episodes

for s in set1 set2; do
  e=${epoch[$s]}
  if [ "$SMOKE" = 1 ] && [ "$e" -gt "$SEL_EPOCHS" ]; then e=$SEL_EPOCHS; fi
  epoch_weights "$s" "$e"
  ft10 "$s" 0
  plan_test "$s" "fcn-sel-e$e-rrtstar" "$R/sel-$s-e$e"
  plan_test "$s" fcn-ft10-rrtstar "$R/ft10s0-$s"
  published "$s"
  hapdata eval "$T/$s"/{"fcn-sel-e$e",fcn-ft10,published}-rrtstar -o "$REP/seltest-$s" \
      --sets none --baseline published-rrtstar
done
