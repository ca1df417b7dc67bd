"""Benchmark: how the web viewer copes with a recording of 1, 5 and 50 episodes x 8 approaches.

A researcher's real question is the paper's comparison over a test set: every test episode
with the results of every approach (``hapdata reproduce``'s ``results/<set>/<approach>/``).
This opens ``hapdata inspect`` recordings of the first 1, 5 and 50 episodes of such a set in
Chromium (software GL, on a virtual X display: the project's screenshot harness,
``tests/inspect/screenshots.py``) and times, from the screen itself:

- ``drawn``: from starting the browser until every view of the default layout is first drawn
  (:func:`drawn`);
- ``open``: until the layout is drawn and the screen has stopped changing (then
  :data:`STILL_S` without a change: the rest of the recording still arriving moves the time
  panel's ruler);
- ``switch``: from a step of the time cursor (the Right arrow key, sent with xdotool to the
  viewer's window) until the screen has changed and stopped changing again. The layout opens
  on the ``episode`` timeline, so the step is the next episode; a 1-episode recording has no
  next episode, so it is timed as the step to its next frame on ``frame`` (what a step costs
  to redraw whatever the number of episodes).

Both include the viewer's own start-up (~30 MB of wasm compiled in software), so read them
as ratios measured in the same run: each size is measured in turn, ``--repeat`` times.
``log`` is the time ``hapdata inspect`` took to log the recording (before the browser opens);
with ``--saved``, the saved recording's chunks and size are printed too (what the viewer's
first render grows with: ``hapdata.inspect.batching``). By default ``hapdata inspect`` leaves
the trees out past 20 episodes; ``--inspect-arg=--trees`` measures them in.

The test set: the real teleoperated bags of ``../shared/data`` ingested (synthetic episodes
of the same size without them) and, per episode, 8 results named as ``reproduce``'s
approaches, made from the episode (not planned: the viewer's cost is the data's shape, not
how it was made): a planned path of :data:`PATH_POINTS` points near the demonstration, a tree
of ``--tree-edges`` edges
(22,000 by default: a 30,000-iteration RRT* plan, ``reproduce``'s default budget, keeps about
0.74 of its samples, measured on the demo's plans), the stats with a 60-point cost curve,
and for the approaches that use a network or a learned cost map a 200 x 200 prediction.

    python benchmarks/inspect_scale.py [--sizes 1,5,50] [--repeat 2] [--work DIR]

Needs chromium, Xvfb and xdotool (``apt-get install -y chromium xvfb xdotool``).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.parse
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from hapdata.episode import Episode  # noqa: E402
from tests.inspect import screenshots as shots  # noqa: E402

DEFAULT_BAGS = REPO.parent / "shared" / "data" / "upo_real_trajs" / "bags"
DEFAULT_WORK = Path(tempfile.gettempdir()) / "hapdata-bench-inspect-scale"
APPROACHES: tuple[tuple[str, str, float, bool], ...] = (
    ("fcn-rrtstar", "prediction", 0.7, True),
    ("rrtstar-social", "social", 0.0, False),
    ("rrtstar-length", "length", 0.0, False),
    ("rtirl-rrtstar", "social", 0.0, False),
    ("rlt-rrtstar", "social", 0.0, False),
    ("medirl-rrtstar", "social", 0.0, True),
    ("published-rrtstar", "prediction", 0.7, True),
    ("oracle-social", "social", 0.0, False),
)
"""``reproduce upo-real``'s approaches (and the demo's oracle): name, cost, bias, and whether
the result carries a prediction (a network's, or a learned cost map)."""
PER_EPISODE_TAB = (160, 50)
"""Where the "Per episode" tab's name is in the 1600 x 1000 window (read off a screenshot)."""
PATH_POINTS = 25
"""Points of each made-up planned path."""
STILL_S = 3.0
"""How long the screen must stay unchanged to count as drawn."""
POLL_S = 0.5
TIMEOUT_S = 900.0
"""Longest wait for the layout to draw (``--timeout``) before the run is reported as timed
out."""


def _episodes(bags: Path, out: Path, n: int) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    have = sorted(out.glob("*.mcap"))
    if len(have) >= n:
        return have[:n]
    found = sorted(bags.glob("*.bag"))[:n]
    if len(found) >= n:
        from hapdata.ingest import IngestOptions, ingest_rosbags, load_profile

        report = ingest_rosbags(found, IngestOptions(out, load_profile("upo")), workers=2,
                                progress="never")
        if report.failures:
            raise SystemExit(f"ingest failed: {report.failures[0]}")
    else:
        print(f"fewer than {n} bags in {bags}: synthesising episodes", flush=True)
        sys.path.insert(0, str(REPO / "benchmarks"))
        from inspect_rrd import _synthetic

        _synthetic(out, n)
    return sorted(out.glob("*.mcap"))[:n]


def _result(episode: Episode, episode_file: Path, out: Path, k: int, seed: int, *, name: str,
            cost: str, bias: float, prediction: bool, edges: int) -> None:
    """Approach ``k``'s result on the episode (its path ``0.15 (k + 1)`` m at most off the
    demonstration), drawn from ``seed``."""
    from hapdata.mcapio import write_result
    from hapdata.results import PlanResult, PlanStats, PredictionGrid, ResultMetadata, Tree
    from hapdata.scene import Path2D

    rng = np.random.default_rng(seed)
    demo = episode.path.xy_m if episode.path is not None else np.zeros((2, 2))
    # A planned path has the points an RRT* path has (~25: 23 on a real bag here), not the
    # demonstration's hundreds (which would make measuring it, not viewing it, the cost).
    demo = demo[np.unique(np.linspace(0, len(demo) - 1, PATH_POINTS).round().astype(int))]
    t = np.linspace(0.0, 1.0, len(demo))
    wobble = 0.15 * (k + 1) * np.sin(np.pi * t)[:, None] * rng.normal(size=(1, 2))
    path = demo + wobble
    # A tree: nodes spread over the window, each joined to a node already in the tree.
    nodes = np.concatenate([[[0.0, 0.0]], rng.uniform(-5.0, 5.0, (edges, 2))])
    parents = (rng.random(edges) * np.arange(1, edges + 1)).astype(np.int64)
    tips = nodes[parents] + 0.25 * (nodes[1:] - nodes[parents]) / np.maximum(
        np.linalg.norm(nodes[1:] - nodes[parents], axis=1, keepdims=True), 1e-9)
    segments = np.stack([nodes[parents], tips], axis=1)
    times = np.concatenate([[0.0], np.sort(rng.uniform(0.01, 1.0, 59))])
    costs = np.concatenate([[np.inf], 12.0 - np.cumsum(rng.uniform(0.0, 0.1, 59))])
    stats = PlanStats(success=True, iterations=30_000, planning_time_s=1.0,
                      time_to_first_solution_s=float(times[1]), final_cost=float(costs[-1]),
                      path_length_m=float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()),
                      cost_curve_time_s=times, cost_curve_cost=costs)
    pred = None
    if prediction:
        label = (episode.label_grid > 127).astype(np.float32)
        noise = rng.random(label.shape, dtype=np.float32) * 0.05
        pred = PredictionGrid((0.8 * label + noise).astype(np.float32))
    meta = ResultMetadata(episode_id=episode.episode_id, episode_file=str(episode_file),
                          planner="rrtstar", cost=cost, bias=bias, seed=seed,
                          stamp_ns=episode.frames[0].stamp_ns if episode.frames else 0)
    write_result(PlanResult(meta, stats, Path2D(path), Tree(segments), pred),
                 out / name / episode_file.name)


def prepare(bags: Path, work: Path, n: int, edges: int) -> tuple[list[Path], Path]:
    """The test set's episodes and its ``results/`` folder (made once)."""
    from hapdata.mcapio import read_episode

    episodes = _episodes(bags, work / "episodes", n)
    results = work / f"results-{edges}-{PATH_POINTS}pt-v2"
    for name, *_ in APPROACHES:
        (results / name).mkdir(parents=True, exist_ok=True)
    for i, path in enumerate(episodes):
        if all((results / a[0] / path.name).is_file() for a in APPROACHES):
            continue
        episode = read_episode(path)
        for k, (name, cost, bias, prediction) in enumerate(APPROACHES):
            # (the wobble grows with the approach's index, never the episode's: with the
            # seed, episode 49's paths were kilometres off and measuring them took minutes)
            _result(episode, path, results, k, 1000 * i + k, name=name, cost=cost, bias=bias,
                    prediction=prediction, edges=edges)
    return episodes, results


@dataclass(frozen=True)
class Timing:
    episodes: int
    log_s: float
    open_s: float
    switch_s: float
    changed: bool
    """Whether the step changed the screen at all."""
    chunks: int = 0
    """Chunks in the saved recording (0: served live, not counted)."""
    mb: float = float("nan")
    """Size of the saved recording, MB."""
    drawn_s: float = float("nan")
    """Seconds until every view of the layout was first drawn (``open_s`` waits, besides,
    for the screen to stop changing)."""


def structure(rrd: Path) -> tuple[int, float]:
    """``(chunks, MB)`` of a saved recording: what the viewer takes in (its first render
    grows with the number of chunks; see hapdata.inspect.batching)."""
    from rerun.chunk import RrdReader

    chunks = sum(1 for _ in RrdReader(rrd).stream().to_chunks())
    return chunks, rrd.stat().st_size / 1e6


def _grab(display: str) -> np.ndarray:
    from PIL import ImageGrab

    return np.asarray(ImageGrab.grab(xdisplay=display).convert("RGB"), np.uint8)


def _differs(a: np.ndarray, b: np.ndarray) -> bool:
    return float((a != b).any(axis=2).mean()) > 1e-4


def _until_still(display: str, start: float, ready: shots.Ready, previous: np.ndarray | None,
                 timeout_s: float = TIMEOUT_S, *, first_ready: list[float] | None = None
                 ) -> tuple[float, np.ndarray, bool]:
    """Seconds from ``start`` until the screen is ready and then unchanged for
    :data:`STILL_S` (the time of the first capture of that still picture); the picture;
    whether it got there within ``timeout_s``. With ``first_ready``, the seconds until a
    capture was first ready (every view drawn, though something, e.g. the time panel's
    ruler as more episodes arrive, may still change) are appended to it."""
    last = previous if previous is not None else _grab(display)
    since = time.monotonic()
    while time.monotonic() - start < timeout_s:
        time.sleep(POLL_S)
        shot = _grab(display)
        if first_ready is not None and not first_ready and ready(shot):
            first_ready.append(time.monotonic() - start)
        if _differs(shot, last):
            last, since = shot, time.monotonic()
        elif time.monotonic() - since >= STILL_S and ready(last):
            return since - start, last, True
    return time.monotonic() - start, last, False


def _picture_table() -> bool:
    """Whether this hapdata draws the plan table as a picture (swatch and name per row);
    before, it was Markdown (text only)."""
    from hapdata.inspect import comparison

    return hasattr(comparison, "comparison_table")


def table_drawn(image: np.ndarray, box: shots.Box) -> bool:
    """The plan table is drawn: every approach's row (its swatch and name), or, where the
    table is Markdown (right of the scene view, before), a table's worth of text in its
    column (not the viewer's "(empty)" or its loading dots: a few hundred dark pixels)."""
    if _picture_table():
        return all(shots.table_rows(image, box, [a[0] for a in APPROACHES]))
    h, w = image.shape[:2]
    column = image[int(0.07 * h):int(0.35 * h), int(0.72 * w):]
    return int((column.max(axis=2) < 120).sum()) >= TABLE_INK


TABLE_INK = 1500
"""Dark pixels of a Markdown plan table with 8 approaches (its text), at least."""


def cost_chart_drawn(image: np.ndarray) -> bool:
    """The cost chart (bottom right, a picture on the charts' dark background) is drawn:
    the background covers a tenth of its view at least (the viewer shows "No data
    available" on its own light background until the picture arrives). Its view is right
    of the table's (before, right of the middle)."""
    from hapdata.inspect.chart import BACKGROUND

    h, w = image.shape[:2]
    left = w // 2
    if _picture_table():
        from hapdata.inspect.blueprint import BOTTOM_WIDTHS

        left = round((BOTTOM_WIDTHS[0] + BOTTOM_WIDTHS[1]) * w)
    view = image[int(0.64 * h):int(0.97 * h), left + 8:]
    return float(shots.color_mask(view, BACKGROUND, 3).mean()) >= 0.1


def drawn(image: np.ndarray) -> bool:
    """Whether the default layout is drawn whole: the scene view's window with every
    approach's colour in it, a prediction view's colour bar beside it, the plan table
    (:func:`table_drawn`) and the cost chart (:func:`cost_chart_drawn`)."""
    from hapdata.inspect.palette import plan_color

    boxes = shots.grid_boxes(image)
    if not boxes:
        return False
    box = boxes[0]
    plans = all(shots.has_colour(box.crop(image), plan_color(k), min_pixels=20, tolerance=12)
                for k in range(len(APPROACHES)))
    beside = [(a, b) for a, b in shots.title_strips(image, box) if a > box.right]
    bar = bool(beside) and shots.bar_below(image, *beside[0], box.bottom,
                                           box.bottom + box.height // 6) is not None
    return plans and bar and table_drawn(image, box) and cost_chart_drawn(image)


def save(paths: list[Path], out: Path, extra: tuple[str, ...] = ()) -> float:
    """``hapdata inspect PATHS --save OUT`` (once per size); its seconds."""
    t0 = time.monotonic()
    subprocess.run([*shots.hapdata_command(), "inspect", *map(str, paths), "--save", str(out),
                    "-q", *extra], check=True, stdout=subprocess.DEVNULL)
    return time.monotonic() - t0


@contextlib.contextmanager
def served_file(rrd: Path) -> Iterator[str]:
    """A saved recording served as ``hapdata inspect --web`` serves one (the ``rerun``
    executable's web and gRPC servers on the loopback interface, the recording in the
    server's memory before a viewer connects); yields the viewer's URL."""
    # The binary itself: the `rerun` script runs it as a child and, stopped, leaves it serving.
    spec = importlib.util.find_spec("rerun_cli")
    binary = Path(spec.origin).parent / "rerun" if spec is not None and spec.origin else None
    exe = str(binary) if binary is not None and binary.is_file() else "rerun"
    grpc, web = shots.free_port(), shots.free_port()
    proc = subprocess.Popen([exe, "--serve-web", "--bind", "127.0.0.1", "--port", str(grpc),
                             "--web-viewer-port", str(web), "--server-memory-limit", "8GiB",
                             str(rrd)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            with socket.socket() as probe:
                if probe.connect_ex(("127.0.0.1", web)) == 0:
                    break
            time.sleep(0.5)
        proxy = urllib.parse.quote(f"rerun+http://127.0.0.1:{grpc}/proxy", safe="")
        yield f"http://127.0.0.1:{web}/?url={proxy}"
    finally:
        shots.stop(proc)


def time_cursor(image: np.ndarray) -> tuple[int, int]:
    """``(x, y)`` of the time cursor's head in the collapsed time panel (a dark triangle
    over the ruler at the bottom of the window; the ruler's row found as the longest dark
    row there)."""
    h = image.shape[0]
    bottom = image[h - 60:].astype(np.int16).mean(axis=2) < 100
    ruler = int(np.argmax(bottom[:-2].sum(axis=1)))
    for row in range(ruler - 14, ruler):
        cols = np.flatnonzero(bottom[row, :-2])
        if 0 < len(cols) < 30:
            return int(cols.mean()), h - 60 + row
    return image.shape[1] // 2, h - 60 + ruler


def measure(paths: list[Path], n: int, display: str, out: Path,
            timeout_s: float = TIMEOUT_S, *, rrd: Path | None = None,
            tab_shot: bool = False, extra: tuple[str, ...] = ()) -> Timing:
    """Serve ``paths`` (``hapdata inspect --web``; or, with ``rrd``, that saved recording of
    them, made when missing), open them, step the cursor; the timings (screenshots in
    ``out``; with ``tab_shot``, the per-episode tab's too, after the timings)."""
    exe = shots.chromium()
    if exe is None:
        raise SystemExit("no chromium")
    t0 = time.monotonic()
    log_s = float("nan")
    if rrd is not None and not rrd.is_file():
        log_s = save(paths, rrd, extra)
    source = served_file(rrd) if rrd is not None else shots.served(
        paths, ["--server-memory", "8GiB", *extra])
    with source as url:
        if rrd is None:
            log_s = time.monotonic() - t0
        # Fewer background requests than the screenshot test's browser: timings, not looks.
        quiet = ("--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--disable-quic")
        env = {**os.environ, "DISPLAY": display}
        start = time.monotonic()
        with shots.browser(exe, url, display, extra=quiet):
            first: list[float] = []
            open_s, before, ok = _until_still(display, start, drawn, None, timeout_s,
                                              first_ready=first)
            shots.save_png(before, out / f"open-{n}.png")
            if not ok:
                return Timing(n, log_s, float("nan"), float("nan"), False)
            # The keyboard to the time panel: a click on its ruler just right of the
            # cursor (the sequence timeline snaps back to the cursor's step; a click in
            # a view's margin, tried first, left the arrow key to that view: no step).
            x, y = time_cursor(before)
            subprocess.run(["xdotool", "mousemove", str(x + 6), str(y), "click", "1"],
                           env=env, check=True)
            time.sleep(STILL_S)
            before = _grab(display)
            subprocess.run(["xdotool", "key", "Right"], env=env, check=True)
            pressed = time.monotonic()
            switch_s, after, ok = _until_still(
                display, pressed, lambda im: _differs(im, before) and drawn(im), before,
                timeout_s)
            shots.save_png(after, out / f"switch-{n}.png")
            timing = Timing(n, log_s, open_s, switch_s if ok else float("nan"),
                            _differs(after, before),
                            *(structure(rrd) if rrd is not None else (0, float("nan"))),
                            drawn_s=first[0] if first else float("nan"))
            if tab_shot:
                # Then the per-episode tab, as a user opens it: a click on its name.
                subprocess.run(["xdotool", "mousemove", *map(str, PER_EPISODE_TAB),
                                "click", "1"], env=env, check=True)
                _, shown, _ = _until_still(display, time.monotonic(),
                                           lambda im: _differs(im, after), after,
                                           timeout_s)
                shots.save_png(shown, out / f"per-episode-{n}.png")
            return timing


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--bags", type=Path, default=DEFAULT_BAGS)
    parser.add_argument("--work", type=Path, default=DEFAULT_WORK)
    parser.add_argument("--sizes", default="1,5,50")
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--tree-edges", type=int, default=22_000)
    parser.add_argument("--timeout", type=float, default=TIMEOUT_S,
                        help="longest wait for a render, seconds")
    parser.add_argument("--out", type=Path, default=None, help="screenshots (default: WORK/shots)")
    parser.add_argument("--saved", type=Path, default=None, metavar="DIR",
                        help="log each size once to DIR/<size>.rrd (kept: `log` is then "
                             "timed once) and serve that file for every repeat")
    parser.add_argument("--tab-shots", action="store_true",
                        help="after each run's timings, screenshot the per-episode tab")
    parser.add_argument("--inspect-arg", action="append", default=[], metavar="ARG",
                        help="an option for hapdata inspect (repeatable), e.g. --no-trees "
                             "or --no-frames: what a recording without that part costs")
    parser.add_argument("--prepare-only", action="store_true",
                        help="make the test set in WORK and stop (no browser)")
    args = parser.parse_args()
    if args.prepare_only:
        episodes, results = prepare(args.bags, args.work, max(int(s) for s in
                                                              args.sizes.split(",")),
                                    args.tree_edges)
        print(f"{len(episodes)} episodes, results in {results}")
        return
    missing = shots.missing_tools() or ("" if shutil.which("xdotool") else "xdotool")
    if missing:
        raise SystemExit(f"cannot run: missing {missing}")
    sizes = [int(s) for s in args.sizes.split(",")]
    episodes, results = prepare(args.bags, args.work, max(sizes), args.tree_edges)
    out = args.out or args.work / "shots"
    load = os.getloadavg()
    print(f"{len(episodes)} episodes x {len(APPROACHES)} approaches ({args.tree_edges} tree "
          f"edges each; inspect {' '.join(args.inspect_arg) or 'as default'}); "
          f"load average {load[0]:.2f} on {os.cpu_count()} CPUs", flush=True)
    timings: dict[int, list[Timing]] = {n: [] for n in sizes}
    with shots.virtual_display() as display:
        for _ in range(args.repeat):
            for n in sizes:
                paths = [*episodes[:n], *(results / a[0] / e.name for a in APPROACHES
                                          for e in episodes[:n])]
                rrd = args.saved / f"{n}.rrd" if args.saved is not None else None
                t = measure(paths, n, display, out, args.timeout, rrd=rrd,
                            tab_shot=args.tab_shots,
                            extra=tuple(args.inspect_arg))
                timings[n].append(t)
                print(f"{n:3d} episodes: log {t.log_s:6.1f} s  drawn {t.drawn_s:6.1f} s  "
                      f"open {t.open_s:6.1f} s  "
                      f"switch {t.switch_s:6.1f} s{'' if t.changed else ' (no change)'}"
                      + (f"  ({t.chunks} chunks, {t.mb:.0f} MB)" if t.chunks else ""),
                      flush=True)
    base = timings[sizes[0]]
    summary = {}
    for n in sizes:
        med = {k: float(np.nanmedian([getattr(t, k) for t in timings[n]]))
               for k in ("log_s", "drawn_s", "open_s", "switch_s")}
        ratio = {k: med[k] / float(np.nanmedian([getattr(t, k) for t in base]))
                 for k in ("drawn_s", "open_s", "switch_s")}
        summary[n] = med | {f"{k}_ratio": v for k, v in ratio.items()}
        print(f"{n:3d} episodes (median of {len(timings[n])}): drawn {med['drawn_s']:.1f} s "
              f"({ratio['drawn_s']:.2f}x), open {med['open_s']:.1f} s "
              f"({ratio['open_s']:.2f}x {sizes[0]}), switch {med['switch_s']:.1f} s "
              f"({ratio['switch_s']:.2f}x), log {med['log_s']:.1f} s")
    after = os.getloadavg()
    print(f"load average after: {after[0]:.2f}")
    (out / "timings.json").write_text(json.dumps(summary, indent=2) + "\n")


if __name__ == "__main__":
    main()
