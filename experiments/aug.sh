#!/usr/bin/env bash
# experiments/aug.sh: the μ-selected fine-tuning with quarter-turn augmentation, on validation.
#
# Produces: docs/results.md, "hapdata train --select-by mu", the paragraph "Augmentation
# (--augment rot90 ...), chosen on validation, not used" (set1 and set2: the best validation
# μ and its epoch, the epochs trained, the median over the epochs, the best validation MSE;
# against the same run without augmentation, R/mu-s0-SET of experiments/selmu2.sh): printed
# at the end from each run's metrics.csv (experiments/lib.sh run_summary). Not taken to the
# test bags, so no test plans.
#
# RECONSTRUCTED from the documentation after the original scratch script (a file outside
# the repository) was lost: the commands below are the ones docs/results.md describes for
# these numbers (the selmu2.sh run "with augmentation (seed 0, selected by μ)"); this script
# has not yet been re-run to the published numbers (only in smoke mode).
#
# The commands, for SET in set1 set2 (EP: the episodes, experiments/lib.sh):
#   hapdata train EP --split SET -o runs/aug-s0-SET --init-from pretrained:synthetic-paper-10k --epochs 40 --patience 8 --seed 0 \
#       --select-by mu --select-scale max --select-alpha 30 --select-iterations 30000 --test-split-part - --augment rot90
#   runs/mu-s0-SET: the same without --augment (experiments/selmu2.sh; trained here if missing)
#
# Time when the docs' numbers were measured: not recorded (set1 trained 20 epochs, set2 11).
#
# Usage (from the repository root, ../shared present):
#   experiments/aug.sh [WORK]            # full: outputs in WORK/full (WORK default experiments/work)
#   SMOKE=1 experiments/aug.sh [WORK]    # smoke: few bags, 1 epoch, 200-iteration validation plans
set -euo pipefail
WORK="${1:-${WORK:-}}"
source "$(dirname "$0")/lib.sh"
setup_episodes

for s in set1 set2; do
  run="$R/aug-s0-$s"
  hapdata train "$EP" --split "$s" -o "$run" --init-from pretrained:synthetic-paper-10k \
      --epochs "$FT_EPOCHS" --patience 8 --seed 0 --select-by mu --select-scale max \
      --select-alpha 30 --select-iterations "$SELECT_ITER" --test-split-part - \
      --augment rot90 $(resume "$run")
  mu "$s" 0
done
for s in set1 set2; do
  run_summary "$R/aug-s0-$s"
  run_summary "$R/mu-s0-$s"
done
