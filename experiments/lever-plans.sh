#!/usr/bin/env bash
# experiments/lever-plans.sh: planners combined by their plans (the plan the members agree on most), on validation.
#
# Produces: docs/results.md, "Combined by their plans": the validation μ (mean, median, far
# plans) of choosing, per episode, the medoid of three learned planners' plans (the plan whose
# summed μ to the other two is least: experiments/agree.py, which looks at the plans alone,
# never at the demonstration), against each member, set1 and set2
# (W/reports/lever-plans-SET/summary.md, paired against the FCN). The members are the three
# validation plan folders experiments/lever-both.sh makes (it is run first, and keeps what
# it already made): the FCN through the default planner (ft10), the FCN sampling with the
# medirl cost (ft10-medirl), and the medirl cost map alone (medirl-rrtstar). A two-seed FCN
# ensemble averages grids and lost on μ (docs/results.md); this combines decisions instead,
# from members that differ more than two seeds of one network do.
#
# The commands, for SET in set1 set2, after experiments/lever-both.sh:
#   python -P experiments/agree.py val/SET/agree val/SET/ft10 val/SET/ft10-medirl val/SET/medirl-rrtstar
#   hapdata eval val/SET/ft10 val/SET/ft10-medirl val/SET/medirl-rrtstar val/SET/agree -o reports/lever-plans-SET --sets none --baseline ft10
#
# Usage (from the repository root, ../shared present):
#   experiments/lever-plans.sh [WORK]            # full: outputs in WORK/full (WORK default experiments/work)
#   SMOKE=1 experiments/lever-plans.sh [WORK]    # smoke: few bags, 1 epoch, 200-iteration plans
set -euo pipefail
WORK="${1:-${WORK:-}}"
"$(dirname "$0")/lever-both.sh" "$WORK"
source "$(dirname "$0")/lib.sh"
for s in set1 set2; do
  rm -rf "$V/$s/agree" "$REP/lever-plans-$s"
  python -P experiments/agree.py "$V/$s/agree" "$V/$s"/{ft10,ft10-medirl,medirl-rrtstar}
  hapdata eval "$V/$s"/{ft10,ft10-medirl,medirl-rrtstar,agree} -o "$REP/lever-plans-$s" \
      --sets none --baseline ft10
done
