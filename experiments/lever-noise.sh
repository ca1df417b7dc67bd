#!/usr/bin/env bash
# experiments/lever-noise.sh: how noisy a one-seed validation score is (the selection-noise lever's first measurement).
#
# Produces: docs/results.md, "Selection noise": the validation μ of one network planned with
# three planner seeds (0, 1, 2: the RRT* sampling alone changes) on the 20 validation bags of
# set1 and set2, the seed-to-seed paired differences (W/reports/lever-noise-SET/summary.md,
# seeds 1 and 2 against seed 0), and the 3-seed mean per bag that a less noisy epoch score
# would use (W/reports/lever-noise-SET/seeds.csv). The network is the one
# experiments/lever-both.sh plans (ft10s0-SET, kept when it exists). This measures the noise a
# choice of epoch or recipe is made under; it does not change the choice.
#
# The commands, for SET in set1 set2 (seed 0's plans are lever-both.sh's val/SET/ft10):
#   hapdata plan VALIDATION_EPISODES -o val/SET/ft10-seedN --model runs/ft10s0-SET --iterations 30000 --prediction-scale max --alpha 30 --seed N   (N = 1, 2)
#   hapdata eval val/SET/ft10 val/SET/ft10-seed1 val/SET/ft10-seed2 -o reports/lever-noise-SET --sets none --baseline ft10
#   python -P experiments/seeds.py reports/lever-noise-SET
#
# Usage (from the repository root, ../shared present):
#   experiments/lever-noise.sh [WORK]            # full: outputs in WORK/full (WORK default experiments/work)
#   SMOKE=1 experiments/lever-noise.sh [WORK]    # smoke: few bags, 1 epoch, 200-iteration plans
set -euo pipefail
WORK="${1:-${WORK:-}}"
source "$(dirname "$0")/lib.sh"
setup_episodes

for s in set1 set2; do
  ft10 "$s" 0
  load_part val "$s" val
  for seed in 0 1 2; do
    out="$V/$s/ft10-seed$seed"
    [ "$seed" = 0 ] && out="$V/$s/ft10"
    planned "$out" ||
      hapdata plan "${val[@]}" -o "$out" --model "$R/ft10s0-$s" --iterations "$ITER" \
          --prediction-scale max --alpha 30 --seed "$seed"
  done
  rm -rf "$REP/lever-noise-$s"
  hapdata eval "$V/$s"/{ft10,ft10-seed1,ft10-seed2} -o "$REP/lever-noise-$s" --sets none \
      --baseline ft10
  python -P experiments/seeds.py "$REP/lever-noise-$s"
done
