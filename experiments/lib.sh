# shellcheck shell=bash
# Shared by every experiments/*.sh: sourced, never run on its own (experiments/README.md).
#
# What it sets up, once per WORK folder, before a script's own commands:
#   - the repository root as the working folder (every path below is relative to it);
#   - W: where this run's outputs go: WORK/full, or WORK/smoke with SMOKE=1 (the two never
#     share a run, a plan or a report);
#   - EP: the episodes of the authors' bags (W/episodes) with the paper's set1 and set2
#     splits, made with the commands of docs/results.md:
#       hapdata ingest rosbag ../shared/data/upo_real_trajs/bags ../shared/data/upo_real_trajs/bags_lz4 -o EP
#       hapdata split EP --list train=.../splits/setN_learning.txt --list test=.../splits/setN_test.txt \
#           --allow-overlap --name setN          # N = 1, 2
#     (the same parts as `hapdata split EP --recipe datasets/upo_real_trajs.toml`, checked; the
#     recipe form also makes set3, whose test part is empty here, and exits 1 on it);
#   - the budgets: the documented ones, or tiny ones with SMOKE=1 (below).
#
# Re-running a script continues where it stopped: a run folder that exists is continued
# with --resume (a finished run is only re-scored), a plan folder with plan.json is kept.
# Delete W to redo everything.

set -euo pipefail

# WORK (the first argument or the environment's) is relative to where the script was started;
# the default, experiments/work (git-ignored), to the repository root.
if [ -n "${WORK:-}" ]; then case $WORK in /*) ;; *) WORK="$PWD/$WORK" ;; esac; fi
cd "$(dirname "${BASH_SOURCE[0]}")/.."
SCRIPT="experiments/$(basename "$0")"

DATA=../shared/data
BAGS=$DATA/upo_real_trajs
PUBLISHED=$DATA/published_models
if [ ! -d "$BAGS/bags" ] || [ ! -d "$BAGS/bags_lz4" ] || [ ! -d "$PUBLISHED" ]; then
  echo "$SCRIPT: error: $DATA (upo_real_trajs/bags, bags_lz4, published_models) is missing;" \
       "run from a clone next to ../shared" >&2
  exit 2
fi
if ! command -v hapdata > /dev/null; then
  echo "$SCRIPT: error: no hapdata command: activate the environment hapdata is installed in" >&2
  exit 2
fi

WORK="${WORK:-experiments/work}"
SMOKE="${SMOKE:-0}"
if [ "$SMOKE" = 1 ]; then W="$WORK/smoke"; else W="$WORK/full"; fi
EP="$W/episodes"   # the episodes and their splits
R="$W/runs"        # training and IRL runs, ensembles
V="$W/val"         # plans on the validation bags, V/SET/APPROACH
T="$W/test"        # plans on the test bags, T/SET/APPROACH
REP="$W/reports"   # hapdata eval reports
mkdir -p "$R" "$V" "$T" "$REP"

# Budgets. The full values are the documented ones; SMOKE=1 keeps every command and option
# of the full run and shrinks only what sets the run time: few bags (12 learning + 3 test
# per set), 1-2 epochs, 200-iteration plans (2,000 for the validation plans inside training). A smoke run shows the script runs as written;
# its numbers mean nothing.
if [ "$SMOKE" = 1 ]; then
  ITER=200              # RRT* iterations of every test and validation plan (full: 30,000)
  SELECT_ITER=2000      # --select-by mu: iterations of each validation plan (full: 30,000)
  FT_EPOCHS=1           # fine-tuning runs, --epochs (full: 40, with --patience 8)
  SEL_EPOCHS=2          # selmu.sh: epochs planned one by one (full: 12)
  PAPER_EPOCHS=1        # the paper's training from random weights (full: 80)
  MEDIRL_EPOCHS=1       # --objective medirl, --epochs (full: 25)
  MEDIRL_BUDGET=(--plan-iterations 200 --val-iterations 2000) # (full: the defaults)
  # (The validation plans that pick a run's best epoch get 2,000 iterations: at 200 a
  # smoke run's 2 validation plans may both find no path, and a run with no solved
  # validation plan has no best checkpoint to plan with.)
  IRL_BUDGET=(--epochs 1 --iterations 200)                     # (full: the defaults)
else
  ITER=30000
  SELECT_ITER=30000
  FT_EPOCHS=40
  SEL_EPOCHS=12
  PAPER_EPOCHS=80
  MEDIRL_EPOCHS=25
  MEDIRL_BUDGET=()
  IRL_BUDGET=()
fi

trap 'echo "$SCRIPT: exit $? after $SECONDS s (SMOKE=$SMOKE, outputs in $W)"' EXIT

# The bag files of a smoke run: the first 12 learning and 3 test bags present of set1's and
# set2's lists (18 bags).
smoke_bags() {
  local list name d n want
  for list in set1_learning set1_test set2_learning set2_test; do
    case $list in *_test) want=3 ;; *) want=12 ;; esac
    n=0
    while read -r name && [ "$n" -lt "$want" ]; do
      for d in bags bags_lz4; do
        if [ -e "$BAGS/$d/$name" ]; then echo "$BAGS/$d/$name"; n=$((n + 1)); break; fi
      done
    done < "$BAGS/splits/$list.txt"
  done | sort -u
}

setup_episodes() {
  local s
  if [ ! -f "$EP/index.parquet" ] || [ ! -f "$EP/ingest.json" ]; then
    if [ "$SMOKE" = 1 ]; then
      local bags
      mapfile -t bags < <(smoke_bags)
      hapdata ingest rosbag "${bags[@]}" -o "$EP"
    else
      hapdata ingest rosbag "$BAGS/bags" "$BAGS/bags_lz4" -o "$EP"
    fi
    hapdata index "$EP"
  fi
  for s in set1 set2; do
    [ -f "$EP/splits/$s.json" ] ||
      hapdata split "$EP" --list "train=$BAGS/splits/${s}_learning.txt" \
          --list "test=$BAGS/splits/${s}_test.txt" --allow-overlap --name "$s"
  done
}

# load_part VAR SPLIT PART: VAR (an array) := the episode files of PART (train, val or test)
# of SPLIT, as training carves them (experiments/parts.py).
load_part() {
  local -n into=$1
  local files
  files=$(python -P experiments/parts.py "$EP" "$2" "$3")
  mapfile -t into <<< "$files"
}

# resume RUN: "--resume" when RUN already holds a run (hapdata train and irl fit continue it
# exactly, and refuse a changed option), nothing otherwise.
resume() { if [ -f "$1/hapdata.json" ]; then echo --resume; fi; }

# planned OUT: true (and says so) when OUT holds a finished hapdata plan (its plan.json).
planned() {
  if [ -f "$1/plan.json" ]; then echo "$SCRIPT: kept $1 (planned before)"; return 0; fi
  return 1
}

# snapshot RUN DEST: DEST := a model folder whose best checkpoint is RUN's last one (the
# weights of the epoch RUN has just trained), so that `hapdata plan --model DEST` plans on
# that epoch's prediction (--model RUN plans on RUN's best epoch).
snapshot() {
  rm -rf "$2.tmp"
  mkdir -p "$2.tmp"
  cp "$1/hapdata.json" "$1/config.json" "$1/last.json" "$1/last.safetensors" "$2.tmp/"
  cp "$2.tmp/last.json" "$2.tmp/best.json"
  rm -rf "$2"
  mv "$2.tmp" "$2"
}

# --- the runs several scripts share (each made once per W) ---

# ft10 SET SEED: fine-tuned from pretrained:synthetic-paper-10k, checkpoint by validation MSE
# (the default of 2026-12-17; docs/results.md "Longer pretraining").
ft10() {
  local run="$R/ft10s$2-$1"
  hapdata train "$EP" --split "$1" -o "$run" --init-from pretrained:synthetic-paper-10k \
      --epochs "$FT_EPOCHS" --patience 8 --seed "$2" $(resume "$run")
}

# mu SET SEED: the same, checkpoint by validation μ (the default since 2026-12-17 evening;
# docs/results.md "hapdata train --select-by mu").
mu() {
  local run="$R/mu-s$2-$1"
  hapdata train "$EP" --split "$1" -o "$run" --init-from pretrained:synthetic-paper-10k \
      --epochs "$FT_EPOCHS" --patience 8 --seed "$2" "${SELECT_MU[@]}" --test-split-part - \
      $(resume "$run")
}

# plan_test SET APPROACH MODEL: the test plans of a network through hapdata's default
# planner (max-scaled prediction, α 30, bias 0.7), ITER iterations, seed 0.
plan_test() {
  local out="$T/$1/$2" test
  planned "$out" && return 0
  load_part test "$1" test
  hapdata plan "${test[@]}" -o "$out" --model "$3" --iterations "$ITER" \
      --prediction-scale max --alpha 30 --seed 0
}

# published SET: the authors' published network for SET through the same planner.
published() { plan_test "$1" published-rrtstar "$PUBLISHED/real_$1.h5"; }

# epoch_of CHECKPOINT.json: the epoch a checkpoint record holds (its first "epoch" field).
epoch_of() { grep -m1 -o '"epoch": *[0-9]*' "$1" | grep -o '[0-9]*$'; }

# epoch_weights SET K: R/sel-SET-eK, the weights of epoch K of the run selmu.sh trains one
# epoch at a time (R/sel-SET: seed 0, from pretrained:synthetic-paper-10k, --patience 8, bit
# for bit the first epochs of the default run R/ft10s0-SET), made if missing.
epoch_weights() {
  local run="$R/sel-$1" snap="$R/sel-$1-e$2"
  [ -f "$snap/best.json" ] && return 0
  if [ -f "$run/last.json" ] && [ "$(epoch_of "$run/last.json")" -gt "$2" ]; then
    echo "$SCRIPT: error: $run is past epoch $2 and $snap is missing; delete $run to" \
         "train it again epoch by epoch" >&2
    return 1
  fi
  hapdata train "$EP" --split "$1" -o "$run" --init-from pretrained:synthetic-paper-10k \
      --epochs "$2" --patience 8 --seed 0 $(resume "$run")
  snapshot "$run" "$snap"
}

# run_summary RUN: one line from RUN/metrics.csv: epochs trained; the lowest validation μ, its
# epoch and the median over the epochs (runs with --select-by mu); the lowest validation MSE
# and its epoch; the range of the epochs' wall times. Ties keep the earlier epoch, as training
# does.
run_summary() {
  awk -F, -v run="$1" '
    NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
    {
      n++; e = $col["epoch"]; t = $col["seconds"] + 0; m = $col["val_mse"] + 0
      if (n == 1 || t < tmin) tmin = t
      if (n == 1 || t > tmax) tmax = t
      if (n == 1 || m < best_mse) { best_mse = m; mse_epoch = e }
      if ("val_mu_m" in col && $col["val_mu_m"] != "") {
        u = $col["val_mu_m"] + 0; k++; mus[k] = u
        if (k == 1 || u < best_mu) { best_mu = u; mu_epoch = e }
      }
    }
    END {
      line = sprintf("%s: %d epochs", run, n)
      if (k > 0) {
        for (i = 2; i <= k; i++) { v = mus[i]; for (j = i - 1; j >= 1 && mus[j] > v; j--) mus[j + 1] = mus[j]; mus[j + 1] = v }
        med = (k % 2) ? mus[(k + 1) / 2] : (mus[k / 2] + mus[k / 2 + 1]) / 2
        line = line sprintf("; best val mu %.3f m at epoch %d (median over the epochs %.3f)", best_mu, mu_epoch, med)
      }
      printf "%s; best val MSE %.5f at epoch %d; epochs %.0f-%.0f s\n", line, best_mse, mse_epoch, tmin, tmax
    }' "$1/metrics.csv"
}

# The options of checkpoint selection by validation μ, as the default (`reproduce upo-real`)
# trains: the plans as the test plans are planned.
SELECT_MU=(--select-by mu --select-scale max --select-alpha 30 --select-iterations "$SELECT_ITER")

# kfold SET RECIPE INIT [TRAIN_OPTION...]: one fine-tuning recipe's held-out plans by K-fold
# cross-validation over SET's learning bags (K: KFOLD_K, default 3; the folds of
# experiments/folds.py, made once and shared by every recipe, so recipes pair bag by bag).
# For each fold I: R/kf-RECIPE-SET-I fine-tunes from INIT on the other folds (the default
# fine-tuning, seed 0, with the options; it chooses its epoch on bags carved from them) and
# plans fold I's bags only (V/SET/kf-RECIPE-I); V/SET/kf-RECIPE then holds every bag's plan.
kfold() {
  local s=$1 r=$2 init=$3 k="${KFOLD_K:-3}" i split run pooled="$V/$1/kf-$2"
  local held=()
  shift 3
  [ -f "$EP/folds/$s/fold0-test.txt" ] || python -P experiments/folds.py "$EP" "$s" "$k" "$EP/folds/$s"
  [ -f "$pooled/.complete" ] && return 0
  for ((i = 0; i < k; i++)); do
    split="$s-kf$i"
    [ -f "$EP/splits/$split.json" ] ||
      hapdata split "$EP" --list "train=$EP/folds/$s/fold$i-train.txt" \
          --list "test=$EP/folds/$s/fold$i-test.txt" --name "$split"
    run="$R/kf-$r-$s-$i"
    hapdata train "$EP" --split "$split" -o "$run" --init-from "$init" \
        --epochs "$FT_EPOCHS" --patience 8 --seed 0 "$@" $(resume "$run")
    load_part held "$split" test
    planned "$V/$s/kf-$r-$i" ||
      hapdata plan "${held[@]}" -o "$V/$s/kf-$r-$i" --model "$run" --iterations "$ITER" \
          --prediction-scale max --alpha 30 --seed 0
  done
  rm -rf "$pooled"
  mkdir -p "$pooled"
  for ((i = 0; i < k; i++)); do cp "$V/$s/kf-$r-$i"/*.mcap "$pooled/"; done
  touch "$pooled/.complete"
}
