#!/usr/bin/env bash
# experiments/lever-seeds.sh: three FCN seeds combined by their plans (the medoid plan) against their mean grid, on validation.
#
# Produces: docs/results.md, "Seeds combined by their plans": the validation μ (mean,
# median, far plans) of three seeds of the default fine-tuning (ft10, seeds 0, 1, 2), each
# through the default planner; of choosing, per episode, the medoid of the three seeds'
# plans (experiments/agree.py: the plan whose summed μ to the other two is least, chosen from
# the plans alone, never the demonstration); and of the three seeds' mean prediction
# (`hapdata ensemble`) through the same planner, set1 and set2
# (W/reports/lever-seeds-SET/summary.md, paired against seed 0). Validation only.
#
# The commands, for SET in set1 set2 and N in 0 1 2 (EP: the episodes, experiments/lib.sh):
#   runs/ft10sN-SET: hapdata train EP --split SET -o runs/ft10sN-SET --init-from pretrained:synthetic-paper-10k --epochs 40 --patience 8 --seed N
#   hapdata plan VALIDATION_EPISODES -o val/SET/ft10 (seed 0; ft10-net1, ft10-net2) --model runs/ft10sN-SET --iterations 30000 --prediction-scale max --alpha 30 --seed 0
#   python -P experiments/agree.py val/SET/agree-seeds val/SET/ft10 val/SET/ft10-net1 val/SET/ft10-net2
#   hapdata ensemble runs/ft10s0-SET runs/ft10s1-SET runs/ft10s2-SET -o runs/ens3-SET
#   hapdata plan VALIDATION_EPISODES -o val/SET/ens3 --model runs/ens3-SET --iterations 30000 --prediction-scale max --alpha 30 --seed 0
#   hapdata eval val/SET/ft10 val/SET/ft10-net1 val/SET/ft10-net2 val/SET/agree-seeds val/SET/ens3 -o reports/lever-seeds-SET --sets none --baseline ft10
#
# Time measured (2026-12-24, 2 cores): see docs/results.md.
#
# Usage (from the repository root, ../shared present):
#   experiments/lever-seeds.sh [WORK]            # full: outputs in WORK/full (WORK default experiments/work)
#   SMOKE=1 experiments/lever-seeds.sh [WORK]    # smoke: few bags, 1 epoch, 200-iteration plans
set -euo pipefail
WORK="${1:-${WORK:-}}"
source "$(dirname "$0")/lib.sh"
setup_episodes

for s in set1 set2; do
  load_part val "$s" val
  for n in 0 1 2; do
    ft10 "$s" "$n"
    out="$V/$s/ft10-net$n"
    [ "$n" = 0 ] && out="$V/$s/ft10"  # the same plans as experiments/lever-both.sh's
    planned "$out" ||
      hapdata plan "${val[@]}" -o "$out" --model "$R/ft10s$n-$s" --iterations "$ITER" \
          --prediction-scale max --alpha 30 --seed 0
  done
  rm -rf "$V/$s/agree-seeds"
  python -P experiments/agree.py "$V/$s/agree-seeds" "$V/$s"/{ft10,ft10-net1,ft10-net2}
  [ -f "$R/ens3-$s/ensemble.json" ] ||
    hapdata ensemble "$R/ft10s0-$s" "$R/ft10s1-$s" "$R/ft10s2-$s" -o "$R/ens3-$s"
  planned "$V/$s/ens3" ||
    hapdata plan "${val[@]}" -o "$V/$s/ens3" --model "$R/ens3-$s" --iterations "$ITER" \
        --prediction-scale max --alpha 30 --seed 0
  rm -rf "$REP/lever-seeds-$s"
  hapdata eval "$V/$s"/{ft10,ft10-net1,ft10-net2,agree-seeds,ens3} -o "$REP/lever-seeds-$s" \
      --sets none --baseline ft10
done
