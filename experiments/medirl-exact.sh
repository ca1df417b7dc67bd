#!/usr/bin/env bash
# experiments/medirl-exact.sh: deep IRL with exact expected visitations against RRT* visitations, on validation.
#
# Produces: docs/medirl.md, "Exact visitations on the real bags": the validation μ (mean,
# median) of the medirl run with --visitations exact against the same run with the RRT*
# estimator (the default), set1 and set2, both started from pretrained:synthetic-paper-10k
# as `reproduce upo-real`'s medirl approach starts (W/reports/medirl-exact-SET/summary.md,
# paired against the RRT* estimator). The better estimator on validation is the one taken
# to the test bags (the last block, run only with TEST=1, once, after the choice).
#
# The commands, for SET in set1 set2 (EP: the episodes, experiments/lib.sh; E: the epochs):
#   hapdata train EP --split SET --objective medirl --init-from pretrained:synthetic-paper-10k -o runs/medirl-EST-SET --epochs E --workers 2 --threads 1 --visitations EST
#       for EST in rrtstar, exact (β 80, the default)
#   hapdata plan VALIDATION_EPISODES -o val/SET/medirl-EST --model runs/medirl-EST-SET --iterations 30000 --bias 0 --seed 0
#   hapdata eval val/SET/medirl-exact val/SET/medirl-rrtstar -o reports/medirl-exact-SET --sets none --baseline medirl-rrtstar
#   TEST=1: hapdata plan TEST_EPISODES -o test/SET/medirl-EST --model runs/medirl-EST-SET --iterations 30000 --bias 0 --seed 0
#
# E is 10 (MEDIRL_EXACT_EPOCHS; the docs' medirl runs had their best epoch at 4-7 of 25).
# Time measured (2026-12-23, 2 cores, little else running): an epoch 27 s (RRT*) and 28 s
# (exact) on set1's 177 learning bags (benchmarks/medirl.py speed).
#
# Usage (from the repository root, ../shared present):
#   experiments/medirl-exact.sh [WORK]            # full: outputs in WORK/full (WORK default experiments/work)
#   SMOKE=1 experiments/medirl-exact.sh [WORK]    # smoke: few bags, 1 epoch, 200-iteration plans
#   TEST=1 experiments/medirl-exact.sh [WORK]     # also the test bags (after the choice)
set -euo pipefail
WORK="${1:-${WORK:-}}"
source "$(dirname "$0")/lib.sh"
setup_episodes

EPOCHS="${MEDIRL_EXACT_EPOCHS:-10}"
[ "$SMOKE" = 1 ] && EPOCHS=1
for s in set1 set2; do
  for est in rrtstar exact; do
    run="$R/medirl-$est-$s"
    hapdata train "$EP" --split "$s" --objective medirl \
        --init-from pretrained:synthetic-paper-10k -o "$run" --epochs "$EPOCHS" \
        --workers 2 --threads 1 --visitations "$est" "${MEDIRL_BUDGET[@]}" $(resume "$run")
  done
  load_part val "$s" val
  for est in rrtstar exact; do
    planned "$V/$s/medirl-$est" ||
      hapdata plan "${val[@]}" -o "$V/$s/medirl-$est" --model "$R/medirl-$est-$s" \
          --iterations "$ITER" --bias 0 --seed 0
  done
  hapdata eval "$V/$s"/medirl-{exact,rrtstar} -o "$REP/medirl-exact-$s" --sets none \
      --baseline medirl-rrtstar
  if [ "${TEST:-0}" = 1 ]; then
    load_part test "$s" test
    for est in rrtstar exact; do
      planned "$T/$s/medirl-$est" ||
        hapdata plan "${test[@]}" -o "$T/$s/medirl-$est" --model "$R/medirl-$est-$s" \
            --iterations "$ITER" --bias 0 --seed 0
    done
    hapdata eval "$T/$s"/medirl-{exact,rrtstar} -o "$REP/medirl-exact-test-$s" --sets none \
        --baseline medirl-rrtstar
  fi
done
