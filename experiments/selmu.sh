#!/usr/bin/env bash
# experiments/selmu.sh: every epoch of the default fine-tuning planned on the validation bags.
#
# Produces: docs/results.md, "Choosing the checkpoint by validation μ: first by a script",
# the first table (set1 and set2: the validation μ of epochs 1-12; the epoch chosen by
# validation MSE and by validation μ). Each epoch's mean μ is its row of
# W/reports/selmu-SET/summary.md (approach sel-eK = epoch K); the epoch chosen by validation
# MSE is the run's best checkpoint (printed at the end).
#
# RECONSTRUCTED from the documentation after the original scratch script (a file outside
# the repository) was lost: the commands below are the ones docs/results.md describes for
# this table, with its data, seeds and budgets; this script has not yet been re-run to the
# published numbers (only in smoke mode). How the original planned one epoch's weights is not
# recorded; here each epoch's `last` checkpoint is copied into a model folder of its own
# (experiments/lib.sh `snapshot`) that `hapdata plan --model` reads.
#
# The commands, for SET in set1 set2 and K in 1..12 (EP: the episodes, experiments/lib.sh):
#   hapdata train EP --split SET -o runs/sel-SET --init-from pretrained:synthetic-paper-10k --epochs K --patience 8 --seed 0 [--resume]
#       (the default fine-tuning, stopped after epoch K and continued exactly with --resume;
#       12 epochs are what a default run trains before its patience ends it)
#   copy runs/sel-SET's last checkpoint to runs/sel-SET-eK (as its best)
#   hapdata plan VALIDATION_EPISODES -o val/SET/sel-eK --model runs/sel-SET-eK --iterations 30000 --prediction-scale max --alpha 30 --seed 0
#       (the 20 validation bags training carves from the learning part: experiments/parts.py)
#   hapdata eval val/SET/sel-e* -o reports/selmu-SET --sets none
#
# Time when the docs' numbers were measured: not recorded (an epoch of this fine-tuning is
# about 10 s on quiet cores, docs/results.md; each epoch adds 20 plans of 30,000 iterations).
#
# Usage (from the repository root, ../shared present):
#   experiments/selmu.sh [WORK]            # full: outputs in WORK/full (WORK default experiments/work)
#   SMOKE=1 experiments/selmu.sh [WORK]    # smoke: few bags, epochs 1-2, 200-iteration plans
set -euo pipefail
WORK="${1:-${WORK:-}}"
source "$(dirname "$0")/lib.sh"
setup_episodes

for s in set1 set2; do
  load_part val "$s" val
  outs=()
  for k in $(seq 1 "$SEL_EPOCHS"); do
    epoch_weights "$s" "$k"
    out="$V/$s/sel-e$k"
    planned "$out" ||
      hapdata plan "${val[@]}" -o "$out" --model "$R/sel-$s-e$k" --iterations "$ITER" \
          --prediction-scale max --alpha 30 --seed 0
    outs+=("$out")
  done
  hapdata eval "${outs[@]}" -o "$REP/selmu-$s" --sets none
  echo "$SCRIPT: $s: chosen by validation MSE: epoch $(epoch_of "$R/sel-$s/best.json")" \
       "(the run's best checkpoint); by validation μ: the lowest mean μ in $REP/selmu-$s/summary.md"
done
