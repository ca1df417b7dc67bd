#!/usr/bin/env bash
# experiments/medirl-random.sh: deep maximum-entropy IRL from random weights on set1 and set2.
#
# Produces: docs/medirl.md, "From random weights (the first version)": the validation μ of
# the sampling biases 0 and 0.5 (the bias is chosen on it: set1 0, set2 0.5 in the docs),
# the medirl row of the test table (mean ± SE, median, ‖F − F_demo‖₁), the other bias's test
# μ, and the pairing against FCN + RRT*. Reports: W/reports/medirl-random-val-SET (the
# validation plans), W/reports/medirl-random-SET (every approach, paired against the
# published network) and W/reports/medirl-random-fcn-SET (paired against hapdata's FCN).
# The other approaches' test plans are experiments/testproto.sh's (run first if missing).
# The runs: R/medirl-SET (in the docs, "hapdata's runs in a scratch folder").
#
# RECONSTRUCTED from the documentation after the original scratch runs and script (outside
# the repository) were lost: the commands below are the ones docs/medirl.md gives for this
# table, with its data, seeds and budgets; this script has not yet been re-run to the
# published numbers (only in smoke mode). The docs name the chosen bias's test plans
# test/SET/medirl-rrtstar; here both biases are planned on the test bags (the docs quote the
# other's μ too) as test/SET/medirl-bias0-rrtstar and medirl-bias0.5-rrtstar, and the row to
# read is the one of the bias with the lower validation μ.
#
# The commands, for SET in set1 set2 and B in 0 0.5 (EP: the episodes, experiments/lib.sh):
#   hapdata train EP --split SET --objective medirl -o runs/medirl-SET --epochs 25 --workers 2 --threads 1
#   hapdata plan VALIDATION_EPISODES -o val/SET/medirl-biasB --model runs/medirl-SET --iterations 30000 --bias B --seed 0
#   hapdata eval val/SET/medirl-bias{0,0.5} -o reports/medirl-random-val-SET --sets none
#   hapdata plan TEST_EPISODES -o test/SET/medirl-biasB-rrtstar --model runs/medirl-SET --iterations 30000 --bias B --seed 0
#   hapdata eval test/SET/{fcn,published,rtirl,rlt}-rrtstar test/SET/rrtstar-{social,length} test/SET/medirl-bias{0,0.5}-rrtstar \
#       -o reports/medirl-random-SET --sets none --baseline published-rrtstar --episodes EP   # and --baseline fcn-rrtstar
#
# Time when the docs' numbers were measured (docs/medirl.md, "Budgets and speed"): an epoch
# of the final head about 107-111 s (median; 2 planning workers, 1 torch thread, load average
# 6-11), so about 45 min of training per set; the plans were not timed.
#
# Usage (from the repository root, ../shared present):
#   experiments/medirl-random.sh [WORK]            # full: outputs in WORK/full (WORK default experiments/work)
#   SMOKE=1 experiments/medirl-random.sh [WORK]    # smoke: few bags, 1 epoch, 200-iteration plans
set -euo pipefail
WORK="${1:-${WORK:-}}"
source "$(dirname "$0")/lib.sh"
setup_episodes

WORK="$WORK" SMOKE="$SMOKE" experiments/testproto.sh
for s in set1 set2; do
  run="$R/medirl-$s"
  hapdata train "$EP" --split "$s" --objective medirl -o "$run" --epochs "$MEDIRL_EPOCHS" \
      --workers 2 --threads 1 "${MEDIRL_BUDGET[@]}" $(resume "$run")
  load_part val "$s" val
  load_part test "$s" test
  for b in 0 0.5; do
    planned "$V/$s/medirl-bias$b" ||
      hapdata plan "${val[@]}" -o "$V/$s/medirl-bias$b" --model "$run" --iterations "$ITER" \
          --bias "$b" --seed 0
    planned "$T/$s/medirl-bias$b-rrtstar" ||
      hapdata plan "${test[@]}" -o "$T/$s/medirl-bias$b-rrtstar" --model "$run" \
          --iterations "$ITER" --bias "$b" --seed 0
  done
  hapdata eval "$V/$s"/medirl-bias{0,0.5} -o "$REP/medirl-random-val-$s" --sets none
  for base in published-rrtstar fcn-rrtstar; do
    out="$REP/medirl-random-$s"
    [ "$base" = fcn-rrtstar ] && out="$REP/medirl-random-fcn-$s"
    hapdata eval "$T/$s"/{fcn,published,rtirl,rlt}-rrtstar "$T/$s"/rrtstar-{social,length} \
        "$T/$s"/medirl-bias{0,0.5}-rrtstar -o "$out" --sets none --baseline "$base" \
        --episodes "$EP"
  done
done
