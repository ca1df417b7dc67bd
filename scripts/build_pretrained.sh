#!/usr/bin/env bash
# Rebuild the shipped weights from nothing (deterministic on CPU for a seed, on the same CPU,
# torch and thread count; docs/training.md):
#
#   scripts/build_pretrained.sh WORK_DIR       # pretrained:synthetic-paper (hapdata/model/weights/
#                                              #   synthetic-paper): the first 5,000 scenes of the
#                                              #   paper's synthetic recipe, 2 epochs of the paper's
#                                              #   training (fp32, seed 0); ~2 min synth + ~2 x 8-20
#                                              #   min training on 2 cores
#   scripts/build_pretrained.sh WORK_DIR 10k   # then pretrained:synthetic-paper-10k: 10,000 scenes,
#                                              #   6 epochs more from the first, the best kept; ~9 min
#                                              #   synth + 6 x 7-12 min training on 2 cores
#   scripts/build_pretrained.sh WORK_DIR 10k-lr1e4  # then pretrained:synthetic-paper-10k-lr1e4:
#                                              #   the same 10,000 scenes, 3 epochs more from
#                                              #   synthetic-paper-10k at Adam 1e-4, the best
#                                              #   kept; ~11 min per epoch on 2 cores
#   scripts/build_pretrained.sh WORK_DIR 10k-ladder  # then pretrained:synthetic-paper-10k-ladder:
#                                              #   the ladder grown from synthetic-paper-10k, the
#                                              #   same 3 epochs at Adam 1e-4 on the same scenes,
#                                              #   the best kept; ~13-20 min per epoch on 2 cores
#
# Each packaged with its model card (python -m hapdata.model.ship).
set -euo pipefail
work="${1:?usage: scripts/build_pretrained.sh WORK_DIR [10k|10k-lr1e4|10k-ladder]}"
stage="${2:-}"
repo="$(cd "$(dirname "$0")/.." && pwd)"
weights="$repo/hapdata/model/weights"
case $stage in ""|10k|10k-lr1e4|10k-ladder) ;; *)
  echo "scripts/build_pretrained.sh: error: unknown stage '$stage' (10k, 10k-lr1e4, 10k-ladder)" >&2
  exit 2 ;;
esac
if [ ! -f "$work/run/best.json" ]; then
  hapdata synth --recipe "$repo/datasets/synthetic_paper.toml" -n 5000 -o "$work/episodes"
  hapdata train "$work/episodes" --split paper -o "$work/run" --epochs 2 --precision fp32
  python -m hapdata.model.ship "$work/run" "$weights/synthetic-paper" \
      "$weights/synthetic-paper/MODEL_CARD.md"
fi
if [ "$stage" = "10k" ] || { [ -n "$stage" ] && [ ! -f "$work/run-10k/best.json" ]; }; then
  hapdata synth --recipe "$repo/datasets/synthetic_paper.toml" -n 10000 -o "$work/episodes-10k"
  hapdata train "$work/episodes-10k" --split paper -o "$work/run-10k" --epochs 6 \
      --precision fp32 --init-from pretrained:synthetic-paper
  python -m hapdata.model.ship "$work/run-10k" "$weights/synthetic-paper-10k" \
      "$weights/synthetic-paper-10k/MODEL_CARD.md"
fi
if [ "$stage" = "10k-lr1e4" ] || [ "$stage" = "10k-ladder" ]; then
  [ -f "$work/episodes-10k/index.parquet" ] ||
    hapdata synth --recipe "$repo/datasets/synthetic_paper.toml" -n 10000 -o "$work/episodes-10k"
fi
if [ "$stage" = "10k-lr1e4" ]; then
  hapdata train "$work/episodes-10k" --split paper -o "$work/run-10k-lr1e4" --epochs 3 \
      --lr 1e-4 --precision fp32 --init-from pretrained:synthetic-paper-10k
  python -m hapdata.model.ship "$work/run-10k-lr1e4" "$weights/synthetic-paper-10k-lr1e4" \
      "$weights/synthetic-paper-10k-lr1e4/MODEL_CARD.md"
fi
if [ "$stage" = "10k-ladder" ]; then
  hapdata train "$work/episodes-10k" --split paper -o "$work/run-10k-ladder" --epochs 3 \
      --architecture ladder --lr 1e-4 --precision fp32 --init-from pretrained:synthetic-paper-10k
  python -m hapdata.model.ship "$work/run-10k-ladder" "$weights/synthetic-paper-10k-ladder" \
      "$weights/synthetic-paper-10k-ladder/MODEL_CARD.md"
fi
