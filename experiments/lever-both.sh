#!/usr/bin/env bash
# experiments/lever-both.sh: both learned signals in one planner (plan --model FCN --cost-model MEDIRL), on validation.
#
# Produces: docs/results.md, "Both learned signals in one planner": the validation μ (mean,
# median, far plans) of RRT* sampling from the FCN's prediction (bias 0.7, max-scaled, α 30:
# hapdata's default planner) with the medirl run's learned cost map as its cost, against the
# same FCN through the default planner (its prediction as the cost) and the medirl map alone
# (uniform RRT*, bias 0), set1 and set2 (W/reports/lever-both-SET/summary.md, paired against
# the FCN). Validation only: a lever is taken to the test bags only if it wins here.
#
# The commands, for SET in set1 set2 (EP: the episodes, experiments/lib.sh):
#   runs/ft10s0-SET: the FCN fine-tuned from pretrained:synthetic-paper-10k, checkpoint by
#       validation MSE (lib.sh ft10; --epochs 40 --patience 8)
#   runs/medirl-rrtstar-SET: medirl from the same pretraining, 10 epochs (experiments/medirl-exact.sh)
#   hapdata plan VALIDATION_EPISODES -o val/SET/ft10 --model runs/ft10s0-SET --iterations 30000 --prediction-scale max --alpha 30 --seed 0
#   hapdata plan VALIDATION_EPISODES -o val/SET/ft10-medirl --model runs/ft10s0-SET --cost-model runs/medirl-rrtstar-SET --iterations 30000 --prediction-scale max --alpha 30 --seed 0
#   hapdata eval val/SET/ft10 val/SET/ft10-medirl val/SET/medirl-rrtstar -o reports/lever-both-SET --sets none --baseline ft10
#
# Time measured (2026-12-23, 2 cores): see docs/results.md.
#
# Usage (from the repository root, ../shared present):
#   experiments/lever-both.sh [WORK]            # full: outputs in WORK/full (WORK default experiments/work)
#   SMOKE=1 experiments/lever-both.sh [WORK]    # smoke: few bags, 1 epoch, 200-iteration plans
set -euo pipefail
WORK="${1:-${WORK:-}}"
source "$(dirname "$0")/lib.sh"
setup_episodes

EPOCHS="${MEDIRL_EXACT_EPOCHS:-10}"
[ "$SMOKE" = 1 ] && EPOCHS=1
for s in set1 set2; do
  ft10 "$s" 0
  medirl="$R/medirl-rrtstar-$s"  # (the same command as medirl-exact.sh's: one run for both)
  hapdata train "$EP" --split "$s" --objective medirl \
      --init-from pretrained:synthetic-paper-10k -o "$medirl" --epochs "$EPOCHS" \
      --workers 2 --threads 1 --visitations rrtstar "${MEDIRL_BUDGET[@]}" $(resume "$medirl")
  load_part val "$s" val
  planned "$V/$s/ft10" ||
    hapdata plan "${val[@]}" -o "$V/$s/ft10" --model "$R/ft10s0-$s" --iterations "$ITER" \
        --prediction-scale max --alpha 30 --seed 0
  planned "$V/$s/ft10-medirl" ||
    hapdata plan "${val[@]}" -o "$V/$s/ft10-medirl" --model "$R/ft10s0-$s" \
        --cost-model "$medirl" --iterations "$ITER" --prediction-scale max --alpha 30 --seed 0
  planned "$V/$s/medirl-rrtstar" ||
    hapdata plan "${val[@]}" -o "$V/$s/medirl-rrtstar" --model "$medirl" \
        --iterations "$ITER" --bias 0 --seed 0
  hapdata eval "$V/$s"/{ft10,ft10-medirl,medirl-rrtstar} -o "$REP/lever-both-$s" --sets none \
      --baseline ft10
done
