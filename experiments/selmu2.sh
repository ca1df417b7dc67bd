#!/usr/bin/env bash
# experiments/selmu2.sh: the default fine-tuning with the checkpoint chosen by validation μ.
#
# Produces: docs/results.md, "hapdata train --select-by mu: the default since 2026-12-17
# (evening)", the first table (set1 and set2: epochs trained, the best epoch by validation μ
# and its μ, the best epoch by validation MSE, the epoch times): printed at the end from each
# run's metrics.csv (experiments/lib.sh run_summary). Its runs R/mu-s0-SET are the ones
# BENCHMARKS.md ("Checkpoint selection by μ") compares with R/ft10s0-SET of
# experiments/test10.sh, and experiments/selmu3.sh, enstest.sh, aug.sh and medirl-fcn.sh
# start from them.
#
# RECONSTRUCTED from the documentation after the original scratch script (a file outside
# the repository) was lost: the command below is the one docs/results.md gives for this
# table, with its data, seed and budgets; this script has not yet been re-run to the
# published numbers (only in smoke mode).
#
# The command, for SET in set1 set2 (EP: the episodes, experiments/lib.sh):
#   hapdata train EP --split SET -o runs/mu-s0-SET --init-from pretrained:synthetic-paper-10k --epochs 40 --patience 8 --seed 0 \
#       --select-by mu --select-scale max --select-alpha 30 --select-iterations 30000 --test-split-part -
#
# Time when the docs' numbers were measured (docs/results.md): set1 18 epochs of 14-35 s,
# set2 23 epochs of 16-24 s, the validation plans included (6-12 and 9-10 s without), while
# other work shared the 2 cores.
#
# Usage (from the repository root, ../shared present):
#   experiments/selmu2.sh [WORK]            # full: outputs in WORK/full (WORK default experiments/work)
#   SMOKE=1 experiments/selmu2.sh [WORK]    # smoke: few bags, 1 epoch, 200-iteration validation plans
set -euo pipefail
WORK="${1:-${WORK:-}}"
source "$(dirname "$0")/lib.sh"
setup_episodes

for s in set1 set2; do
  mu "$s" 0
done
for s in set1 set2; do
  run_summary "$R/mu-s0-$s"
done
