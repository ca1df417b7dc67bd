#!/usr/bin/env bash
# experiments/lever-varied.sh: pretraining on more varied synthetic scenes (more layouts, more people), measured by the synthetic test MSE and by K-fold cross-validation of the default fine-tuning on the real learning bags.
#
# Produces: docs/results.md, "More varied synthetic scenes": the weights of
# experiments/lever-pretrain.sh's lever (pretrained:synthetic-paper-10k trained PRE_EPOCHS
# epochs more at Adam 1e-4), but trained on 10,000 scenes of datasets/synthetic_varied.toml
# (the authors' four maps and the three procedural kinds, 1-6 people, groups twice as
# likely) instead of the paper's recipe again; their MSE on the paper recipe's synthetic test
# part (the synthetic goal: <= 0.0070) and on the varied recipe's own; then, for set1 and set2,
# the default fine-tuning (checkpoint by validation μ) from them, scored as
# experiments/lever-kfold.sh scores a recipe (3 nested folds over the 197 learning bags,
# every bag planned by the network that did not learn from it), paired bag by bag against the
# default's folds (kf-mu) and against the same continuation on the paper's scenes
# (kf-pre-lr1e4: so the scenes are the only difference) in W/reports/lever-varied-SET.
# Both are made here if missing (lever-kfold.sh's and lever-pretrain.sh's commands).
#
# The commands (EP: the real episodes, S: the paper's synthetic scenes, SV: the varied ones;
# experiments/lib.sh):
#   hapdata synth --recipe datasets/synthetic_varied.toml -n 10000 -o SV
#   hapdata train SV --split varied -o runs/pre-varied --init-from pretrained:synthetic-paper-10k --lr 1e-4 --epochs 3 --precision fp32
#   hapdata train S --split paper -o runs/pre-varied-on-paper --init-from runs/pre-varied --evaluate-only
#   hapdata train SV --split varied -o runs/pre-shipped-on-varied --init-from pretrained:synthetic-paper-10k --evaluate-only
#   then for SET in set1 set2, I in 0..2 (as lever-kfold.sh, INIT runs/pre-varied):
#   hapdata train EP --split SET-kfI -o runs/kf-pre-varied-SET-I --init-from runs/pre-varied --epochs 40 --patience 8 --seed 0 --select-by mu --select-scale max --select-alpha 30 --select-iterations 30000
#   hapdata plan FOLD_I_EPISODES -o val/SET/kf-pre-varied-I --model runs/kf-pre-varied-SET-I --iterations 30000 --prediction-scale max --alpha 30 --seed 0
#   hapdata eval val/SET/kf-mu val/SET/kf-pre-lr1e4 val/SET/kf-pre-varied -o reports/lever-varied-SET --sets none --baseline kf-mu
#   python -P experiments/paired.py reports/lever-varied-SET kf-mu grid_mse
#   (and the same two against kf-pre-lr1e4: reports/lever-varied-vs-lr1e4-SET)
#
# Time measured (2026-12-24, 2 cores): see docs/results.md.
#
# Usage (from the repository root, ../shared present):
#   experiments/lever-varied.sh [WORK]            # full: outputs in WORK/full (WORK default experiments/work)
#   SMOKE=1 experiments/lever-varied.sh [WORK]    # smoke: 200 scenes, 1 epoch, few bags, short plans
set -euo pipefail
WORK="${1:-${WORK:-}}"
source "$(dirname "$0")/lib.sh"
setup_episodes

if [ "$SMOKE" = 1 ]; then SCENES=200; PRE_EPOCHS=1; else SCENES=10000; PRE_EPOCHS=3; fi
S="$W/synth-10k"
SV="$W/synth-varied-10k"
lr1e4="$R/pre-lr1e4"
pre="$R/pre-varied"
# The paper's scenes (for the synthetic test MSE) and the continuation on them (the pairing).
[ -f "$S/index.parquet" ] ||
  hapdata synth --recipe datasets/synthetic_paper.toml -n "$SCENES" -o "$S"
[ -f "$S/index.parquet" ] || hapdata index "$S"
hapdata train "$S" --split paper -o "$lr1e4" --init-from pretrained:synthetic-paper-10k \
    --lr 1e-4 --epochs "$PRE_EPOCHS" --precision fp32 $(resume "$lr1e4")
[ -f "$SV/index.parquet" ] ||
  hapdata synth --recipe datasets/synthetic_varied.toml -n "$SCENES" -o "$SV"
[ -f "$SV/index.parquet" ] || hapdata index "$SV"
hapdata train "$SV" --split varied -o "$pre" --init-from pretrained:synthetic-paper-10k \
    --lr 1e-4 --epochs "$PRE_EPOCHS" --precision fp32 $(resume "$pre")
run_summary "$pre"
# Each start on the other recipe's test part.
[ -f "$R/pre-varied-on-paper/hapdata.json" ] ||
  hapdata train "$S" --split paper -o "$R/pre-varied-on-paper" --init-from "$pre" --evaluate-only
[ -f "$R/pre-shipped-on-varied/hapdata.json" ] ||
  hapdata train "$SV" --split varied -o "$R/pre-shipped-on-varied" \
      --init-from pretrained:synthetic-paper-10k --evaluate-only
[ -f "$R/pre-lr1e4-on-varied/hapdata.json" ] ||
  hapdata train "$SV" --split varied -o "$R/pre-lr1e4-on-varied" --init-from "$lr1e4" --evaluate-only

for s in ${KFOLD_SETS:-set1 set2}; do
  kfold "$s" mu pretrained:synthetic-paper-10k "${SELECT_MU[@]}"
  kfold "$s" pre-lr1e4 "$lr1e4" "${SELECT_MU[@]}"
  kfold "$s" pre-varied "$pre" "${SELECT_MU[@]}"
  for base in mu pre-lr1e4; do
    rep="$REP/lever-varied-$s"
    [ "$base" = mu ] || rep="$REP/lever-varied-vs-lr1e4-$s"
    rm -rf "$rep"
    if [ "$base" = mu ]; then
      hapdata eval "$V/$s"/kf-{mu,pre-lr1e4,pre-varied} -o "$rep" --sets none --baseline kf-mu
    else
      hapdata eval "$V/$s"/kf-{pre-lr1e4,pre-varied} -o "$rep" --sets none --baseline kf-pre-lr1e4
    fi
    python -P experiments/paired.py "$rep" "kf-$base" grid_mse  # eval pairs μ, not MSE
  done
  for ((i = 0; i < ${KFOLD_K:-3}; i++)); do  # each fold alone: how much the folds differ
    rm -rf "$REP/lever-varied-$s-fold$i"
    hapdata eval "$V/$s/kf-mu-$i" "$V/$s/kf-pre-varied-$i" -o "$REP/lever-varied-$s-fold$i" \
        --sets none --baseline "kf-mu-$i"
  done
done
