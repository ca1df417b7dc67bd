#!/usr/bin/env bash
# experiments/lever-ladder.sh: the ladder architecture (MSFCN8's branches, the coarse one back to the grid in three x2 steps with U-Net skips) against MSFCN8, measured by the synthetic test MSE and by K-fold cross-validation of the default fine-tuning on the real learning bags.
#
# Produces: docs/results.md, "An architecture beside MSFCN8": the ladder
# (ModelConfig.architecture, hapdata/model/architecture.py) grown from
# pretrained:synthetic-paper-10k (its two new convs at identity, so it starts as that
# network's function) and trained PRE_EPOCHS epochs more at Adam 1e-4 on the paper's
# synthetic scenes, exactly as experiments/lever-pretrain.sh continues MSFCN8 (runs/pre-lr1e4),
# so the architecture is the only difference; its MSE on the synthetic test part (the
# synthetic goal: <= 0.0070); then, for set1 and set2, the default fine-tuning (checkpoint by
# validation μ) from it, scored as experiments/lever-kfold.sh scores a recipe (3 nested folds
# over the 197 learning bags, every bag planned by the network that did not learn from it),
# paired bag by bag against the default's folds (kf-mu) and against MSFCN8's same
# continuation (kf-pre-lr1e4) in W/reports/lever-ladder-SET. Both are made here if missing
# (lever-kfold.sh's and lever-pretrain.sh's commands).
#
# The commands (EP: the real episodes, S: the paper's synthetic scenes; experiments/lib.sh):
#   hapdata synth --recipe datasets/synthetic_paper.toml -n 10000 -o S
#   hapdata train S --split paper -o runs/pre-ladder --init-from pretrained:synthetic-paper-10k --architecture ladder --lr 1e-4 --epochs 3 --precision fp32
#   then for SET in set1 set2, I in 0..2 (as lever-kfold.sh, INIT runs/pre-ladder):
#   hapdata train EP --split SET-kfI -o runs/kf-pre-ladder-SET-I --init-from runs/pre-ladder --epochs 40 --patience 8 --seed 0 --select-by mu --select-scale max --select-alpha 30 --select-iterations 30000
#   hapdata plan FOLD_I_EPISODES -o val/SET/kf-pre-ladder-I --model runs/kf-pre-ladder-SET-I --iterations 30000 --prediction-scale max --alpha 30 --seed 0
#   hapdata eval val/SET/kf-mu val/SET/kf-pre-lr1e4 val/SET/kf-pre-ladder -o reports/lever-ladder-SET --sets none --baseline kf-mu
#   python -P experiments/paired.py reports/lever-ladder-SET kf-mu grid_mse
#   (and the same two against kf-pre-lr1e4: reports/lever-ladder-vs-lr1e4-SET)
#
# Time measured (2026-12-24, 2 cores): see docs/results.md.
#
# Usage (from the repository root, ../shared present):
#   experiments/lever-ladder.sh [WORK]            # full: outputs in WORK/full (WORK default experiments/work)
#   SMOKE=1 experiments/lever-ladder.sh [WORK]    # smoke: 200 scenes, 1 epoch, few bags, short plans
#   KFOLD_SETS=set2 LR1E4=0 experiments/lever-ladder.sh [WORK]  # one set, without MSFCN8's continuation
set -euo pipefail
WORK="${1:-${WORK:-}}"
source "$(dirname "$0")/lib.sh"
setup_episodes

if [ "$SMOKE" = 1 ]; then SCENES=200; PRE_EPOCHS=1; else SCENES=10000; PRE_EPOCHS=3; fi
S="$W/synth-10k"
lr1e4="$R/pre-lr1e4"
pre="$R/pre-ladder"
[ -f "$S/index.parquet" ] ||
  hapdata synth --recipe datasets/synthetic_paper.toml -n "$SCENES" -o "$S"
[ -f "$S/index.parquet" ] || hapdata index "$S"
LR1E4="${LR1E4:-1}"  # 0: without MSFCN8's continuation (the secondary comparison)
[ "$LR1E4" = 0 ] ||
  hapdata train "$S" --split paper -o "$lr1e4" --init-from pretrained:synthetic-paper-10k \
      --lr 1e-4 --epochs "$PRE_EPOCHS" --precision fp32 $(resume "$lr1e4")
hapdata train "$S" --split paper -o "$pre" --init-from pretrained:synthetic-paper-10k \
    --architecture ladder --lr 1e-4 --epochs "$PRE_EPOCHS" --precision fp32 $(resume "$pre")
[ "$LR1E4" = 0 ] || run_summary "$lr1e4"
run_summary "$pre"

for s in ${KFOLD_SETS:-set1 set2}; do
  kfold "$s" mu pretrained:synthetic-paper-10k "${SELECT_MU[@]}"
  [ "$LR1E4" = 0 ] || kfold "$s" pre-lr1e4 "$lr1e4" "${SELECT_MU[@]}"
  kfold "$s" pre-ladder "$pre" "${SELECT_MU[@]}"
  bases=(mu); [ "$LR1E4" = 0 ] || bases+=(pre-lr1e4)
  for base in "${bases[@]}"; do
    rep="$REP/lever-ladder-$s"
    [ "$base" = mu ] || rep="$REP/lever-ladder-vs-lr1e4-$s"
    rm -rf "$rep"
    if [ "$base" = mu ] && [ "$LR1E4" = 0 ]; then
      hapdata eval "$V/$s"/kf-{mu,pre-ladder} -o "$rep" --sets none --baseline kf-mu
    elif [ "$base" = mu ]; then
      hapdata eval "$V/$s"/kf-{mu,pre-lr1e4,pre-ladder} -o "$rep" --sets none --baseline kf-mu
    else
      hapdata eval "$V/$s"/kf-{pre-lr1e4,pre-ladder} -o "$rep" --sets none --baseline kf-pre-lr1e4
    fi
    python -P experiments/paired.py "$rep" "kf-$base" grid_mse  # eval pairs μ, not MSE
  done
  for ((i = 0; i < ${KFOLD_K:-3}; i++)); do  # each fold alone: how much the folds differ
    rm -rf "$REP/lever-ladder-$s-fold$i"
    hapdata eval "$V/$s/kf-mu-$i" "$V/$s/kf-pre-ladder-$i" -o "$REP/lever-ladder-$s-fold$i" \
        --sets none --baseline "kf-mu-$i"
  done
done
