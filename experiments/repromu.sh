#!/usr/bin/env bash
# experiments/repromu.sh: the default reproduce run, checkpoint by validation μ, timed.
#
# Produces: docs/results.md, "Where this leaves the goals", the paragraph
# "The default run with the checkpoint chosen by validation μ" (2026-12-17 evening): its
# wall time, peak RSS, the time of each step and its report (1 s plans: FCN μ, the published
# network, medirl, RLT, RTIRL, RRT* on length and on the authors' social cost). The report is W/repromu/report/; the wall time and peak RSS are
# printed at the end, the steps' times are in W/repromu/steps/.
#
# RECONSTRUCTED from the documentation after the original scratch script (a file outside
# the repository) was lost: the command below is the one docs/results.md gives for this run;
# this script has not yet been re-run to the published numbers (only in smoke mode).
#
# The command:
#   hapdata reproduce upo-real --bags ../shared/data/upo_real_trajs/bags ../shared/data/upo_real_trajs/bags_lz4 \
#       -o repromu --sets 1 --published ../shared/data/published_models \
#       --init-from pretrained:synthetic-paper-10k --patience 8 --select-by mu --medirl-init-from pretrained:synthetic-paper-10k
#   (the options spell out what the defaults were then, and are today: the FCN fine-tuned from
#   pretrained:synthetic-paper-10k, stopped 8 epochs after its best, the checkpoint chosen by
#   validation μ; the medirl cost network started from the same pretraining's features)
#
# Time when the docs' numbers were measured (docs/results.md): 49 min 27 s of wall time, peak RSS
# 1.5 GB, while two other trainings shared the 2 cores (load average about 4): ingest 30 s,
# index 7 s, FCN fine-tuning 857 s (18 epochs), RTIRL 461 s, RLT 477 s, deep IRL 752 s, the
# seven plan steps 369 s, the report 10 s.
#
# Usage (from the repository root, ../shared present):
#   experiments/repromu.sh [WORK]            # full: outputs in WORK/full (WORK default experiments/work)
#   SMOKE=1 experiments/repromu.sh [WORK]    # smoke: 15 of set1's bags, 1 epoch of each learner,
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
  hapdata reproduce upo-real --bags "${bags[@]}" -o "$W/repromu" --sets 1 --published "$PUBLISHED" \
    --init-from pretrained:synthetic-paper-10k --patience 8 --select-by mu \
    --medirl-init-from pretrained:synthetic-paper-10k "${budget[@]}"
