#!/usr/bin/env bash
# experiments/lever-kfold.sh: the checkpoint-choice recipe (by validation MSE or by validation μ) measured by k-fold cross-validation.
#
# Produces: docs/results.md, "The recipe by k-fold cross-validation": for set1 and set2,
# the held-out μ (mean, median, far plans) and grid MSE over all 197 learning bags of
# the default fine-tuning with its checkpoint chosen by validation MSE (`--select-by loss`)
# and by validation μ (`--select-by mu`, the default of `reproduce upo-real`), each fold's
# network planning only the bags of its own held-out fold (W/reports/lever-kfold-SET/
# summary.md, paired against the MSE choice). The choice between the two was made on 20
# validation bags (docs/results.md, "hapdata train --select-by mu"); this scores it on ten
# times as many, the nested way: each run chooses its epoch on the share it carves from its
# own K-1 learning folds (experiments/folds.py), never on the fold that scores it.
#
# The commands, for SET in set1 set2 and I in 0..K-1 (K=3, EP: the episodes, experiments/lib.sh):
#   python -P experiments/folds.py EP SET 3 EP/folds/SET
#   hapdata split EP --list train=EP/folds/SET/foldI-train.txt --list test=EP/folds/SET/foldI-test.txt --name SET-kfI
#   hapdata train EP --split SET-kfI -o runs/kf-loss-SET-I --init-from pretrained:synthetic-paper-10k --epochs 40 --patience 8 --seed 0
#   hapdata train EP --split SET-kfI -o runs/kf-mu-SET-I (the same) --select-by mu --select-scale max --select-alpha 30 --select-iterations 30000
#   hapdata plan FOLD_I_EPISODES -o val/SET/kf-RECIPE-I --model runs/kf-RECIPE-SET-I --iterations 30000 --prediction-scale max --alpha 30 --seed 0
#   (the folds' plans copied into val/SET/kf-RECIPE, one folder of 197 plans per recipe)
#   hapdata eval val/SET/kf-loss val/SET/kf-mu -o reports/lever-kfold-SET --sets none --baseline kf-loss
#   hapdata eval val/SET/kf-loss-I val/SET/kf-mu-I -o reports/lever-kfold-SET-foldI --sets none --baseline kf-loss-I
#
# K=3, not 5: the six μ-selected runs (each plans its carved validation bags every epoch)
# are most of the time, and 3 folds fit the 2-core machine's session; each run still
# learns from two thirds of the learning bags (131 of 197). KFOLD_K=5 runs the same with 5;
# KFOLD_SETS="set1" (default "set1 set2") runs one set.
#
# Time measured (2026-12-24, 2 cores): see docs/results.md.
#
# Usage (from the repository root, ../shared present):
#   experiments/lever-kfold.sh [WORK]            # full: outputs in WORK/full (WORK default experiments/work)
#   SMOKE=1 experiments/lever-kfold.sh [WORK]    # smoke: few bags, 1 epoch, 200-iteration plans
set -euo pipefail
WORK="${1:-${WORK:-}}"
source "$(dirname "$0")/lib.sh"
setup_episodes

K="${KFOLD_K:-3}"
for s in ${KFOLD_SETS:-set1 set2}; do
  kfold "$s" loss pretrained:synthetic-paper-10k
  kfold "$s" mu pretrained:synthetic-paper-10k "${SELECT_MU[@]}"
  rm -rf "$REP/lever-kfold-$s"
  hapdata eval "$V/$s"/kf-{loss,mu} -o "$REP/lever-kfold-$s" --sets none --baseline kf-loss
  for ((i = 0; i < K; i++)); do  # each fold alone: how much the folds differ
    rm -rf "$REP/lever-kfold-$s-fold$i"
    hapdata eval "$V/$s/kf-loss-$i" "$V/$s/kf-mu-$i" -o "$REP/lever-kfold-$s-fold$i" \
        --sets none --baseline "kf-loss-$i"
  done
done
