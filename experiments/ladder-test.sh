#!/usr/bin/env bash
# experiments/ladder-test.sh: the test bags, once, for the fine-tuning from the ladder's pretraining (the lever experiments/lever-ladder.sh chose by K-fold validation), against the published networks and the previous default.
#
# Produces: docs/results.md, "An architecture beside MSFCN8", the test table: for set1 and
# set2, the default fine-tuning (checkpoint by validation μ, seed 0) started from the ladder's
# pretraining (R/pre-ladder of experiments/lever-ladder.sh, made here if missing) instead of
# pretrained:synthetic-paper-10k, its test plans (30,000 iterations, seed 0), the published
# network's through the same planner, and, last, the previous default's (R/mu-s0-SET of
# experiments/selmu2.sh: the same command from pretrained:synthetic-paper-10k; fine-tuning
# is deterministic on a CPU, so these are the runs and plans of docs/results.md's test
# tables), paired against the published network in W/reports/ladder-test-SET and against the
# previous default in W/reports/ladder-test-vs-default-SET.
#
# The commands, for SET in set1 set2 (EP: the episodes, experiments/lib.sh):
#   hapdata train EP --split SET -o runs/ladder-s0-SET --init-from runs/pre-ladder --epochs 40 --patience 8 --seed 0 \
#       --select-by mu --select-scale max --select-alpha 30 --select-iterations 30000 --test-split-part -
#   hapdata plan TEST_EPISODES -o test/SET/fcn-ladder-rrtstar --model runs/ladder-s0-SET --iterations 30000 --prediction-scale max --alpha 30 --seed 0
#   hapdata plan TEST_EPISODES -o test/SET/published-rrtstar --model PUBLISHED/real_SET.h5 (the same options)
#   hapdata eval test/SET/fcn-ladder-rrtstar test/SET/published-rrtstar -o reports/ladder-test-SET --sets none --baseline published-rrtstar
#   then the previous default (experiments/selmu2.sh's run, test/SET/fcn-mu-rrtstar) and
#   hapdata eval test/SET/{fcn-mu,fcn-ladder,published}-rrtstar -o reports/ladder-test-vs-default-SET --sets none --baseline fcn-mu-rrtstar
#
# Time measured (2026-12-24, 2 cores): see docs/results.md.
#
# Usage (from the repository root, ../shared present):
#   experiments/ladder-test.sh [WORK]            # full: outputs in WORK/full (WORK default experiments/work)
#   SMOKE=1 experiments/ladder-test.sh [WORK]    # smoke: few bags, 1 epoch, short plans
#   DEFAULT=0 experiments/ladder-test.sh [WORK]  # without the previous default's runs
#   LADDER=0 DEFAULT_SETS=set1 experiments/ladder-test.sh [WORK]  # only the previous default's, set1
set -euo pipefail
WORK="${1:-${WORK:-}}"
source "$(dirname "$0")/lib.sh"
setup_episodes

pre="$R/pre-ladder"
if [ ! -f "$pre/best.safetensors" ]; then
  if [ "$SMOKE" = 1 ]; then scenes=200; epochs=1; else scenes=10000; epochs=3; fi
  S="$W/synth-10k"
  [ -f "$S/index.parquet" ] ||
    hapdata synth --recipe datasets/synthetic_paper.toml -n "$scenes" -o "$S"
  [ -f "$S/index.parquet" ] || hapdata index "$S"
  hapdata train "$S" --split paper -o "$pre" --init-from pretrained:synthetic-paper-10k \
      --architecture ladder --lr 1e-4 --epochs "$epochs" --precision fp32 $(resume "$pre")
fi
for s in set1 set2; do
  [ "${LADDER:-1}" = 1 ] || break
  run="$R/ladder-s0-$s"
  hapdata train "$EP" --split "$s" -o "$run" --init-from "$pre" --epochs "$FT_EPOCHS" \
      --patience 8 --seed 0 "${SELECT_MU[@]}" --test-split-part - $(resume "$run")
  run_summary "$run"
  plan_test "$s" fcn-ladder-rrtstar "$run"
  published "$s"
  rm -rf "$REP/ladder-test-$s"
  hapdata eval "$T/$s"/{fcn-ladder,published}-rrtstar -o "$REP/ladder-test-$s" \
      --sets none --baseline published-rrtstar
done
[ "${DEFAULT:-1}" = 1 ] || exit 0
for s in ${DEFAULT_SETS:-set1 set2}; do
  mu "$s" 0
  plan_test "$s" fcn-mu-rrtstar "$R/mu-s0-$s"
  rm -rf "$REP/ladder-test-vs-default-$s"
  hapdata eval "$T/$s"/{fcn-mu,fcn-ladder,published}-rrtstar \
      -o "$REP/ladder-test-vs-default-$s" --sets none --baseline fcn-mu-rrtstar
done
