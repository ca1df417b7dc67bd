#!/usr/bin/env bash
# experiments/testproto.sh: the paper's set1 and set2 protocols, every approach but medirl, on one budget.
#
# Produces: docs/medirl.md, "From random weights (the first version)", the rows of the test
# table other than medirl's (published model, hapdata's FCN, RTIRL, RLT, RRT* on the hand-set
# social cost and on length; set1 and set2), and their ‖F − F_demo‖₁: the test plans "as the
# project planned them (30,000 RRT* iterations per plan, seed 0)". The same plans make the
# tables of docs/irl.md "Every approach on one planning budget" and the default-planner rows
# of docs/results.md "The paper's set1 protocol" / "set2 protocol". Reports:
# W/reports/testproto-SET/summary.md (paired against the published network).
# experiments/medirl-random.sh adds the medirl rows to these plans.
#
# RECONSTRUCTED from the documentation after the original scratch script (a file outside
# the repository) was lost: the commands below are the ones docs/results.md, docs/irl.md and
# docs/medirl.md give for these runs and plans; this script has not yet been re-run to the
# published numbers (only in smoke mode). One option is inferred, not written in the docs'
# commands: hapdata's FCN (from random weights, the paper's settings) "stopped at epoch 37 of
# 80 after 16 epochs without a better validation loss, best at epoch 21" on set1 (38 and 22 on
# set2) and --patience was off by default, so it is trained with --patience 16.
#
# The commands, for SET in set1 set2 (EP: the episodes, experiments/lib.sh):
#   hapdata train EP --split SET -o runs/SET --epochs 80 --patience 16
#   hapdata irl fit EP --split SET --method rtirl -o runs/SET-rtirl       # the authors' settings (defaults)
#   hapdata irl fit EP --split SET --method rlt -o runs/SET-rlt
#   hapdata plan TEST_EPISODES -o test/SET/APPROACH --iterations 30000 --seed 0 OPTIONS, for
#       fcn-rrtstar        --model runs/SET --prediction-scale max --alpha 30
#       published-rrtstar  --model ../shared/data/published_models/real_SET.h5 --prediction-scale max --alpha 30
#       rtirl-rrtstar      --model runs/SET-rtirl
#       rlt-rrtstar        --model runs/SET-rlt
#       rrtstar-social     --cost social
#       rrtstar-length     --cost length
#   hapdata eval test/SET/{fcn,published,rtirl,rlt}-rrtstar test/SET/rrtstar-{social,length} -o reports/testproto-SET \
#       --sets none --baseline published-rrtstar
#
# Time when the docs' numbers were measured (docs/irl.md): RTIRL and RLT learning 214 s and
# 239 s on set2 with 2 workers on a quiet machine, 28 and 14 min on set1 under load 7-10; the
# FCN's training and the plans were not timed.
#
# Usage (from the repository root, ../shared present):
#   experiments/testproto.sh [WORK]            # full: outputs in WORK/full (WORK default experiments/work)
#   SMOKE=1 experiments/testproto.sh [WORK]    # smoke: few bags, 1 epoch, 200-iteration plans
set -euo pipefail
WORK="${1:-${WORK:-}}"
source "$(dirname "$0")/lib.sh"
setup_episodes

for s in set1 set2; do
  hapdata train "$EP" --split "$s" -o "$R/$s" --epochs "$PAPER_EPOCHS" --patience 16 \
      $(resume "$R/$s")
  for m in rtirl rlt; do
    hapdata irl fit "$EP" --split "$s" --method "$m" -o "$R/$s-$m" "${IRL_BUDGET[@]}" \
        $(resume "$R/$s-$m")
  done

  plan_test "$s" fcn-rrtstar "$R/$s"
  published "$s"
  load_part test "$s" test
  for m in rtirl rlt; do
    planned "$T/$s/$m-rrtstar" ||
      hapdata plan "${test[@]}" -o "$T/$s/$m-rrtstar" --model "$R/$s-$m" \
          --iterations "$ITER" --seed 0
  done
  for c in social length; do
    planned "$T/$s/rrtstar-$c" ||
      hapdata plan "${test[@]}" -o "$T/$s/rrtstar-$c" --cost "$c" --iterations "$ITER" --seed 0
  done
  hapdata eval "$T/$s"/{fcn,published,rtirl,rlt}-rrtstar "$T/$s"/rrtstar-{social,length} \
      -o "$REP/testproto-$s" --sets none --baseline published-rrtstar
done
