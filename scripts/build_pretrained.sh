#!/usr/bin/env bash
# Rebuild the shipped weights pretrained:synthetic-paper (hapdata/train/weights/synthetic-paper)
# from nothing: the first 5,000 scenes of the paper's synthetic recipe, 2 epochs of the
# paper's training (fp32, seed 0), packaged with its model card. Deterministic on CPU for
# a seed (on the same CPU, torch and thread count; docs/training.md).
#
#   scripts/build_pretrained.sh WORK_DIR      # ~2 min synth + ~2 x 8-20 min training on 2 cores
set -euo pipefail
work="${1:?usage: scripts/build_pretrained.sh WORK_DIR}"
repo="$(cd "$(dirname "$0")/.." && pwd)"
hapdata synth --recipe "$repo/datasets/synthetic_paper.toml" -n 5000 -o "$work/episodes"
hapdata index "$work/episodes"
hapdata train "$work/episodes" --split paper -o "$work/run" --epochs 2 --precision fp32
python -m hapdata.train.ship "$work/run" "$repo/hapdata/train/weights/synthetic-paper" \
    "$repo/hapdata/train/weights/synthetic-paper/MODEL_CARD.md"
