#!/usr/bin/env bash
# experiments/lever-pretrain.sh: better synthetic pretraining, measured by its synthetic test MSE and by K-fold cross-validation of the default fine-tuning on the real learning bags.
#
# Produces: docs/results.md, "Longer pretraining at a lower learning rate": the synthetic
# validation and test MSE of pretrained:synthetic-paper-10k trained PRE_EPOCHS epochs more on
# its own 10,000 scenes at Adam 1e-4 (its validation loss had levelled off at 1e-3: 0.00852,
# 0.00853 in its last two epochs; the model card), against the shipped weights on the same
# test part (the goal of the synthetic recipe: <= 0.0070); then, for set1 and set2, the default
# fine-tuning (checkpoint by validation μ) from those weights against the same from the shipped
# ones, scored as experiments/lever-kfold.sh scores a recipe: 3 nested folds over the 197
# learning bags, every bag planned by the network that did not learn from it, paired bag by
# bag (W/reports/lever-pretrain-SET/summary.md). The shipped weights' folds (kf-mu) are
# lever-kfold.sh's, made here if missing.
#
# The commands (EP: the real episodes, S: the synthetic ones; experiments/lib.sh):
#   hapdata synth --recipe datasets/synthetic_paper.toml -n 10000 -o S        (the model card's scenes)
#   hapdata train S --split paper -o runs/pre-lr1e4 --init-from pretrained:synthetic-paper-10k --lr 1e-4 --epochs 3 --precision fp32
#   hapdata train S --split paper -o runs/pre-shipped --init-from pretrained:synthetic-paper-10k --evaluate-only
#   then for SET in set1 set2, I in 0..2 (as lever-kfold.sh, INIT runs/pre-lr1e4):
#   hapdata train EP --split SET-kfI -o runs/kf-pre-lr1e4-SET-I --init-from runs/pre-lr1e4 --epochs 40 --patience 8 --seed 0 --select-by mu --select-scale max --select-alpha 30 --select-iterations 30000
#   hapdata plan FOLD_I_EPISODES -o val/SET/kf-pre-lr1e4-I --model runs/kf-pre-lr1e4-SET-I --iterations 30000 --prediction-scale max --alpha 30 --seed 0
#   hapdata eval val/SET/kf-mu val/SET/kf-pre-lr1e4 -o reports/lever-pretrain-SET --sets none --baseline kf-mu
#   python -P experiments/paired.py reports/lever-pretrain-SET kf-mu grid_mse   (the grid MSE paired too)
#
# Time measured (2026-12-24, 2 cores): see docs/results.md.
#
# Usage (from the repository root, ../shared present):
#   experiments/lever-pretrain.sh [WORK]            # full: outputs in WORK/full (WORK default experiments/work)
#   SMOKE=1 experiments/lever-pretrain.sh [WORK]    # smoke: 200 scenes, 1 epoch, few bags, short plans
set -euo pipefail
WORK="${1:-${WORK:-}}"
source "$(dirname "$0")/lib.sh"
setup_episodes

if [ "$SMOKE" = 1 ]; then SCENES=200; PRE_EPOCHS=1; else SCENES=10000; PRE_EPOCHS=3; fi
S="$W/synth-10k"
pre="$R/pre-lr1e4"
[ -f "$S/index.parquet" ] ||
  hapdata synth --recipe datasets/synthetic_paper.toml -n "$SCENES" -o "$S"
[ -f "$S/index.parquet" ] || hapdata index "$S"
hapdata train "$S" --split paper -o "$pre" --init-from pretrained:synthetic-paper-10k \
    --lr 1e-4 --epochs "$PRE_EPOCHS" --precision fp32 $(resume "$pre")
# The shipped weights on the same synthetic test part, for the pairing of the MSE.
[ -f "$R/pre-shipped/hapdata.json" ] ||
  hapdata train "$S" --split paper -o "$R/pre-shipped" --init-from pretrained:synthetic-paper-10k \
      --evaluate-only
run_summary "$pre"

for s in ${KFOLD_SETS:-set1 set2}; do
  kfold "$s" mu pretrained:synthetic-paper-10k "${SELECT_MU[@]}"
  kfold "$s" pre-lr1e4 "$pre" "${SELECT_MU[@]}"
  rm -rf "$REP/lever-pretrain-$s"
  hapdata eval "$V/$s"/kf-{mu,pre-lr1e4} -o "$REP/lever-pretrain-$s" --sets none --baseline kf-mu
  python -P experiments/paired.py "$REP/lever-pretrain-$s" kf-mu grid_mse  # eval pairs μ, not MSE
  for ((i = 0; i < ${KFOLD_K:-3}; i++)); do  # each fold alone: how much the folds differ
    rm -rf "$REP/lever-pretrain-$s-fold$i"
    hapdata eval "$V/$s/kf-mu-$i" "$V/$s/kf-pre-lr1e4-$i" -o "$REP/lever-pretrain-$s-fold$i" \
        --sets none --baseline "kf-mu-$i"
  done
done
