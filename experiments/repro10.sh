#!/usr/bin/env bash
# experiments/repro10.sh: the default reproduce run of 2026-12-17 (checkpoint by validation loss), timed.
#
# Produces: docs/results.md, "Where this leaves the goals", the paragraph
# "The default run, measured again with the then default" (2026-12-17): its wall time, peak
# RSS, the time of each step and its report (1 s plans: FCN μ, the published network, RTIRL,
# RLT; medirl from random weights). The report is W/repro10/report/; the wall time and
# peak RSS are printed at the end, the steps' times are in W/repro10/steps/.
#
# RECONSTRUCTED from the documentation after the original scratch script (a file outside
# the repository) was lost: the command below is the one docs/results.md gives for this run;
# this script has not yet been re-run to the published numbers (only in smoke mode).
#
# The command:
#   hapdata reproduce upo-real --bags ../shared/data/upo_real_trajs/bags ../shared/data/upo_real_trajs/bags_lz4 \
#       -o repro10 --sets 1 --published ../shared/data/published_models \
#       --init-from pretrained:synthetic-paper-10k --patience 8 --select-by loss --medirl-init-from none
#   (the options spell out the defaults of that day: the FCN fine-tuned from
#   pretrained:synthetic-paper-10k, stopped 8 epochs after its best validation loss, which
#   picks the checkpoint; its medirl step started from random weights, "the run began before
#   the deep-IRL default changed", docs/results.md. Today's defaults are experiments/repromu.sh's.)
#
# Time when the docs' numbers were measured (docs/results.md): 31 min 49 s of wall time, peak RSS
# 1.4 GB (load average 4-6 from other runs): ingest 43 s, index 9 s, FCN fine-tuning 250 s
# (12 epochs), RTIRL 502 s, RLT 419 s, deep IRL (medirl, 30 epochs) 335 s, the seven plan
# steps 335 s, the report 10 s.
#
# Usage (from the repository root, ../shared present):
#   experiments/repro10.sh [WORK]            # full: outputs in WORK/full (WORK default experiments/work)
#   SMOKE=1 experiments/repro10.sh [WORK]    # smoke: 15 of set1's bags, 1 epoch of each learner,
#                                            # 2,000-iteration plans instead of 1 s ones
set -euo pipefail
WORK="${1:-${WORK:-}}"
source "$(dirname "$0")/lib.sh"

if [ "$SMOKE" = 1 ]; then
  mapfile -t bags < <(smoke_bags | grep -F -f <(sed "s|^|/|" "$BAGS/splits/set1_learning.txt" "$BAGS/splits/set1_test.txt"))
  # 2,000 iterations per plan: reproduce's validation plans (which pick the FCN's and
  # medirl's best epochs) take --iterations too, and a run needs one solved to have a best.
  budget=(--epochs 1 --irl-epochs 1 --irl-iterations 200 --medirl-epochs 1 --medirl-iterations 200
          --iterations 2000)
else
  bags=("$BAGS/bags" "$BAGS/bags_lz4")
  budget=()
fi
/usr/bin/time -f "$SCRIPT: hapdata reproduce: wall %e s, peak RSS %M KB" \
  hapdata reproduce upo-real --bags "${bags[@]}" -o "$W/repro10" --sets 1 --published "$PUBLISHED" \
    --init-from pretrained:synthetic-paper-10k --patience 8 --select-by loss \
    --medirl-init-from none "${budget[@]}"
