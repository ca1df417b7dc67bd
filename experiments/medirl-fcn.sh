#!/usr/bin/env bash
# experiments/medirl-fcn.sh: deep IRL started from the real μ-selected FCN's features, on validation.
#
# Produces: docs/medirl.md, "From the pretrained features", the paragraph "Starting the cost
# network from that real FCN's features instead": the validation μ (mean, median) of the
# medirl run started from R/mu-s0-SET against the one started from
# pretrained:synthetic-paper-10k, set1 and set2 (W/reports/medirl-fcn-SET/summary.md, paired
# against the pretrained start). Not taken to the test bags, so no test plans.
#
# RECONSTRUCTED from the documentation after the original scratch script (a file outside
# the repository) was lost: the commands below are the ones docs/medirl.md gives for these
# numbers, with its data, seeds and budgets; this script has not yet been re-run to the
# published numbers (only in smoke mode).
#
# The commands, for SET in set1 set2 (EP: the episodes, experiments/lib.sh):
#   runs/mu-s0-SET: the μ-selected FCN (experiments/selmu2.sh; trained here if missing)
#   hapdata train EP --split SET --objective medirl --init-from runs/mu-s0-SET -o runs/medirl-fcn-SET --epochs 25 --workers 2 --threads 1
#   hapdata train EP --split SET --objective medirl --init-from pretrained:synthetic-paper-10k -o runs/medirl-pre-SET --epochs 25 --workers 2 --threads 1
#   hapdata plan VALIDATION_EPISODES -o val/SET/APPROACH --model RUN --iterations 30000 --bias 0 --seed 0
#       for medirl-fcn-bias0 (runs/medirl-fcn-SET), medirl-pre-bias0 (runs/medirl-pre-SET)
#   hapdata eval val/SET/medirl-fcn-bias0 val/SET/medirl-pre-bias0 -o reports/medirl-fcn-SET --sets none --baseline medirl-pre-bias0
#
# Time when the docs' numbers were measured (docs/medirl.md): the run from the pretrained
# features 25 epochs of 15-30 s on the shared cores; the run from the FCN's features and the
# plans were not timed.
#
# Usage (from the repository root, ../shared present):
#   experiments/medirl-fcn.sh [WORK]            # full: outputs in WORK/full (WORK default experiments/work)
#   SMOKE=1 experiments/medirl-fcn.sh [WORK]    # smoke: few bags, 1 epoch, 200-iteration plans
set -euo pipefail
WORK="${1:-${WORK:-}}"
source "$(dirname "$0")/lib.sh"
setup_episodes

for s in set1 set2; do
  mu "$s" 0
  for start in fcn pre; do
    run="$R/medirl-$start-$s"
    init="$R/mu-s0-$s"
    [ "$start" = pre ] && init=pretrained:synthetic-paper-10k
    hapdata train "$EP" --split "$s" --objective medirl --init-from "$init" -o "$run" \
        --epochs "$MEDIRL_EPOCHS" --workers 2 --threads 1 "${MEDIRL_BUDGET[@]}" $(resume "$run")
  done
  load_part val "$s" val
  for start in fcn pre; do
    planned "$V/$s/medirl-$start-bias0" ||
      hapdata plan "${val[@]}" -o "$V/$s/medirl-$start-bias0" --model "$R/medirl-$start-$s" \
          --iterations "$ITER" --bias 0 --seed 0
  done
  hapdata eval "$V/$s"/medirl-{fcn,pre}-bias0 -o "$REP/medirl-fcn-$s" --sets none \
      --baseline medirl-pre-bias0
done
