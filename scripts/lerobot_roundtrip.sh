#!/usr/bin/env bash
# hapdata and LeRobot 0.4.4 in ONE environment: `hapdata export lerobot` -> LeRobot's own
# `LeRobotDataset` -> `hapdata inspect` of the same episodes (docs/exports.md has the
# recorded output).
#
# LeRobot 0.4.4 (the newest for Python 3.11) pins rerun-sdk>=0.24,<0.27 and torch<2.11;
# hapdata takes rerun-sdk 0.24-0.41 (hapdata.inspect.compat) and torch>=2.2, so pip
# resolves both: rerun-sdk 0.26.x and a torch 2.10 (a CUDA build from PyPI: several GB).
# Not run in CI (the download); run it by hand:
#
#     bash scripts/lerobot_roundtrip.sh [WORK_DIR]
#
# Episodes: three real bags of ../shared/data when there, else a tiny synthetic set.
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WORK="${1:-${TMPDIR:-/tmp}/hapdata-lerobot-roundtrip}"
VENV="$WORK/venv"
BAGS="$REPO/../shared/data/upo_real_trajs/bags"
mkdir -p "$WORK"

echo "== one environment: lerobot 0.4.4 and hapdata"
python3 -m venv "$VENV"
# shellcheck disable=SC1091
. "$VENV/bin/activate"
pip install -q --upgrade pip
pip install -q "lerobot==0.4.4" -e "$REPO"
pip check || true  # (lists any conflict pip let through; none expected)
python - <<'EOF'
from importlib.metadata import version
for name in ("lerobot", "rerun-sdk", "torch", "datasets", "hapdata"):
    print(f"{name} {version(name)}")
EOF

echo "== episodes"
DATA="$WORK/episodes"
rm -rf "$DATA" "$WORK/lerobot" "$WORK/inspect.rrd"
if ls "$BAGS"/*.bag >/dev/null 2>&1; then
    mapfile -t bags < <(ls "$BAGS"/*.bag | head -3)
    hapdata ingest rosbag "${bags[@]}" -o "$DATA" -q
else
    hapdata synth --help >/dev/null
    hapdata demo -o "$WORK/demo" --size tiny -q
    DATA="$WORK/demo/episodes"
fi
hapdata index "$DATA" -q

echo "== hapdata export lerobot"
hapdata export lerobot "$DATA" -o "$WORK/lerobot" -q

echo "== LeRobotDataset (lerobot's own loader)"
python - "$WORK/lerobot" <<'EOF'
import sys

from lerobot.datasets.lerobot_dataset import LeRobotDataset

ds = LeRobotDataset("hapdata/upo", root=sys.argv[1])
frame = ds[0]
print(f"LeRobotDataset: {ds.num_episodes} episodes, {ds.num_frames} frames at {ds.fps} fps")
print("frame 0:", {k: tuple(v.shape) for k, v in frame.items() if hasattr(v, "shape")})
EOF

echo "== hapdata inspect (the same episodes, this environment's Rerun)"
hapdata inspect "$DATA" --save "$WORK/inspect.rrd"
RERUN="$(python -c 'import hapdata.inspect.viewer as v; print(v.rerun_executable())')"
"$RERUN" rrd verify "$WORK/inspect.rrd"
echo "round trip done: $WORK"
