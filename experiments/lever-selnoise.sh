#!/usr/bin/env bash
# experiments/lever-selnoise.sh: the epoch chosen on a less noisy validation score (a smoothed curve, several plans per bag), measured by k-fold cross-validation.
#
# Produces: docs/results.md, "A less noisy epoch score": for set1 and set2, the held-out μ
# and grid MSE over all 197 learning bags of the default fine-tuning (checkpoint by
# validation μ) with its epoch chosen on a less noisy score, against the default's (one
# 30,000-iteration plan per validation bag and epoch), scored as experiments/lever-kfold.sh
# scores a recipe: 3 nested folds, every bag planned by the network that did not learn from
# it, paired bag by bag (W/reports/lever-selnoise-SET/summary.md). The recipes (RECIPES,
# default "sm3 seeds3"):
#   sm3:    --select-smooth 3: the score of an epoch is the mean validation μ of its last 3
#           epochs (no more planning; patience counts the smoothed score);
#   seeds3: --select-seeds 3: three plans per validation bag and epoch, each its own seed,
#           an episode's μ their mean (three times the validation planning).
# The window (3) and the number of seeds (3) were set before any run. The default's folds
# (kf-mu) are lever-kfold.sh's, made here if missing.
#
# The commands, for SET in set1 set2, I in 0..2, RECIPE in RECIPES with its OPTION (EP: the
# real episodes; experiments/lib.sh, kfold):
#   hapdata train EP --split SET-kfI -o runs/kf-RECIPE-SET-I --init-from pretrained:synthetic-paper-10k --epochs 40 --patience 8 --seed 0 --select-by mu --select-scale max --select-alpha 30 --select-iterations 30000 OPTION
#   hapdata plan FOLD_I_EPISODES -o val/SET/kf-RECIPE-I --model runs/kf-RECIPE-SET-I --iterations 30000 --prediction-scale max --alpha 30 --seed 0
#   hapdata eval val/SET/kf-mu val/SET/kf-RECIPE... -o reports/lever-selnoise-SET --sets none --baseline kf-mu
#   python -P experiments/paired.py reports/lever-selnoise-SET kf-mu grid_mse   (the grid MSE paired too)
#
# Time measured (2026-12-24, 2 cores): see docs/results.md.
#
# Usage (from the repository root, ../shared present):
#   experiments/lever-selnoise.sh [WORK]            # full: outputs in WORK/full (WORK default experiments/work)
#   SMOKE=1 experiments/lever-selnoise.sh [WORK]    # smoke: few bags, 1 epoch, short plans
#   RECIPES=sm3 KFOLD_SETS=set2 experiments/lever-selnoise.sh [WORK]   # one recipe, one set
set -euo pipefail
WORK="${1:-${WORK:-}}"
source "$(dirname "$0")/lib.sh"
setup_episodes

declare -A OPTION=([sm3]="--select-smooth 3" [seeds3]="--select-seeds 3")
recipes=(${RECIPES:-sm3 seeds3})
for s in ${KFOLD_SETS:-set1 set2}; do
  kfold "$s" mu pretrained:synthetic-paper-10k "${SELECT_MU[@]}"
  for r in "${recipes[@]}"; do
    [ -n "${OPTION[$r]:-}" ] || { echo "$SCRIPT: error: unknown recipe $r" >&2; exit 2; }
    # shellcheck disable=SC2086  # (an option and its value)
    kfold "$s" "$r" pretrained:synthetic-paper-10k "${SELECT_MU[@]}" ${OPTION[$r]}
  done
  rm -rf "$REP/lever-selnoise-$s"
  hapdata eval "$V/$s/kf-mu" "${recipes[@]/#/$V/$s/kf-}" -o "$REP/lever-selnoise-$s" \
      --sets none --baseline kf-mu
  python -P experiments/paired.py "$REP/lever-selnoise-$s" kf-mu grid_mse
  for ((i = 0; i < ${KFOLD_K:-3}; i++)); do  # each fold alone: how much the folds differ
    fold=()
    for r in "${recipes[@]}"; do fold+=("$V/$s/kf-$r-$i"); done
    rm -rf "$REP/lever-selnoise-$s-fold$i"
    hapdata eval "$V/$s/kf-mu-$i" "${fold[@]}" -o "$REP/lever-selnoise-$s-fold$i" \
        --sets none --baseline "kf-mu-$i" > /dev/null
  done
  for r in "${recipes[@]}"; do
    for ((i = 0; i < ${KFOLD_K:-3}; i++)); do run_summary "$R/kf-$r-$s-$i"; done
  done
done
