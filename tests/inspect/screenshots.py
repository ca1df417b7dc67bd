"""The Rerun web viewer as a user sees it: serve a recording, screenshot it, check pixels.

``hapdata inspect PATH... --web`` serves the recording; a visible Chromium on a virtual X
display (Xvfb) opens the viewer's URL with software GL (SwiftShader through ANGLE: plain
``--headless --screenshot`` captures only the loading screen), waits for the viewer to
draw, and the whole display is captured (Pillow's ``ImageGrab`` on the X display). The
checks then look for what the default layout must show without a click: the input grid
(not one uniform colour), the people's, the goal's, the demonstration's and each plan's
colours where the scene has them, a prediction with contrast, the training curves.

Where the metre view is on the screen is found from the picture itself: the input grid's
free cells have a colour nothing else in the viewer has (:data:`FREE`), so the largest
block of it is the 10 m window, and a point ``(x, y)`` of the scene frame is at
``left + (x + 5) / 10 * width``, ``top + (5 - y) / 10 * height`` (the view looks straight
down, so the plane's scale is uniform).

As a script, it makes the three screenshots the issue asks for and writes them, with a
``checks.json``, to ``--out``:

    python -m tests.inspect.screenshots --out shots [--demo DIR] [--wait 40]

``--demo DIR`` is a ``hapdata demo`` folder (made with ``--size tiny`` when absent): its
episodes with their three plans (the demo's recording), one real episode with the demo
model's plan when ``../shared/data`` is there (else a demo episode), and the training run.
``tests/inspect/test_screenshots.py`` runs the same (skipped without Chromium or Xvfb).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

from hapdata.inspect.episode import TITLE_GAP_M, TITLE_HEIGHT_M
from hapdata.inspect.palette import COLOR, CURVE_COLORS, plan_color
from hapdata.inspect.result import LEGEND_GAP_M
from hapdata.references import resolve_entry

Rgb = tuple[int, int, int]
Image = npt.NDArray[np.uint8]

SCREEN = (1600, 1000)
"""Size of the virtual display and of the browser window, pixels."""
DEFAULT_WAIT_S = 40.0
"""How long the viewer gets to load its wasm, receive the recording and draw, at least."""
SETTLE_S = 240.0
"""After that, how much longer to wait for the screen to be ready and stop changing (two
captures 5 s apart alike): on a busy machine (load 10 on 2 cores) the software renderer
took over 2 minutes to draw a recording with its results."""
FREE: Rgb = COLOR["free"]
TOLERANCE = 40
"""Largest per-channel difference of a pixel that counts as a colour."""

SHARED_DATA = Path(__file__).resolve().parents[3] / "shared" / "data"
"""``../shared/data`` next to the checkout (a real bag for the episode shot)."""

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


def chromium() -> str | None:
    """The Chromium (or Chrome) executable, else None."""
    return next((p for p in map(shutil.which, CHROMIUM_NAMES) if p), None)


def missing_tools() -> str:
    """What is missing to take screenshots ('' when nothing is)."""
    missing = [name for name, found in (("chromium", chromium()),
                                        ("Xvfb", shutil.which("Xvfb"))) if not found]
    try:
        from PIL import features
        if not features.check("xcb"):
            missing.append("Pillow with XCB (ImageGrab of an X display)")
    except ImportError:
        missing.append("Pillow")
    return ", ".join(missing)


# --- processes -----------------------------------------------------------------------------

def _stop(proc: subprocess.Popen[bytes] | subprocess.Popen[str], sig: int = signal.SIGTERM,
          timeout_s: float = 15.0) -> None:
    """Stop one process this module started (by its id), killing it if it lingers."""
    if proc.poll() is not None:
        return
    proc.send_signal(sig)
    try:
        proc.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


stop = _stop


def save_png(image: Image, out: Path) -> None:
    """Write a capture to ``out`` (PNG, its folder made)."""
    from PIL import Image as PilImage

    out.parent.mkdir(parents=True, exist_ok=True)
    PilImage.fromarray(image).save(out, optimize=True)


@contextlib.contextmanager
def virtual_display(size: tuple[int, int] = SCREEN) -> Iterator[str]:
    """An Xvfb display (``:N``, the first free number) for the duration of the block."""
    read_fd, write_fd = os.pipe()
    proc = subprocess.Popen(
        ["Xvfb", "-displayfd", str(write_fd), "-screen", "0", f"{size[0]}x{size[1]}x24",
         "-nolisten", "tcp"], pass_fds=(write_fd,), stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL)
    os.close(write_fd)
    try:
        with os.fdopen(read_fd) as pipe:
            number = pipe.readline().strip()
        if not number:
            raise RuntimeError("Xvfb did not start")
        yield f":{number}"
    finally:
        _stop(proc)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def hapdata_command() -> list[str]:
    """The ``hapdata`` command of this Python (the tree first on the path)."""
    found = shutil.which("hapdata", path=str(Path(sys.executable).parent))
    return [found] if found else [sys.executable, "-m", "hapdata.cli.main"]


SERVE_ATTEMPTS = 3
"""Tries at serving, each on fresh ports: a free port can be taken by another process's
connection before the server binds it (CI saw "exited with status 1" once)."""


@contextlib.contextmanager
def served(paths: Sequence[str | Path], extra: Sequence[str] = ()) -> Iterator[str]:
    """``hapdata inspect PATHS --web`` running; yields the viewer's URL."""
    for attempt in range(1, SERVE_ATTEMPTS + 1):
        grpc, web = free_port(), free_port()
        proc = subprocess.Popen([*hapdata_command(), "inspect", *map(str, paths), "--web",
                                 "-q", "--grpc-port", str(grpc), "--web-port", str(web),
                                 *extra],
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        try:
            url, lines = announced_url(proc)
            if url:
                yield url
                return
            said = "".join(lines)
            if "Address already in use" not in said or attempt == SERVE_ATTEMPTS:
                raise RuntimeError("hapdata inspect --web did not serve:\n" + said)
        finally:
            _stop(proc, signal.SIGINT, 60.0)


def announced_url(proc: subprocess.Popen[str], timeout_s: float = 300.0
                   ) -> tuple[str, list[str]]:
    """The viewer URL ``hapdata inspect --web`` prints ('' if it ends or times out first)
    and the lines it printed until then."""
    assert proc.stdout is not None
    lines: list[str] = []
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        lines.append(line)
        if line.startswith("web viewer: "):
            return line.split()[2], lines
    return "", lines


Ready = Callable[[Image], bool]
"""Whether a capture shows what the shot is about (not the loading screen)."""


def _settled(display: str, wait_s: float, settle_s: float, ready: Ready
             ) -> tuple[Image, bool]:
    """The display's picture once it is ready and has stopped changing (two captures 5 s
    apart alike), or the last one after ``settle_s`` more; and whether it was ready."""
    from PIL import ImageGrab

    def grab() -> Image:
        return np.asarray(ImageGrab.grab(xdisplay=display).convert("RGB"), np.uint8)

    time.sleep(wait_s)
    previous = grab()
    deadline = time.monotonic() + settle_s
    while time.monotonic() < deadline:
        time.sleep(5.0)
        shot = grab()
        still = float((shot != previous).any(axis=2).mean()) < 1e-4
        previous = shot
        if still and ready(shot):
            return shot, True
    return previous, ready(previous)


def screenshot(url: str, display: str, out: Path, *, wait_s: float = DEFAULT_WAIT_S,
               settle_s: float = SETTLE_S, size: tuple[int, int] = SCREEN,
               ready: Ready = lambda _: True, attempts: int = 2) -> Image:
    """Open ``url`` in a visible Chromium on ``display``, wait for it to draw (``ready``),
    capture the display to ``out`` (PNG) and return it as ``(H, W, 3)`` RGB.

    A browser whose viewer never gets ready is closed and a fresh one opened, up to
    ``attempts`` times: on a loaded machine the web viewer sometimes shows the recording
    empty (0 entities) and stays so until reloaded (seen about once in ten loads here).
    """
    from PIL import Image as PilImage

    exe = chromium()
    if exe is None:
        raise RuntimeError("no Chromium")
    shot = np.zeros((size[1], size[0], 3), np.uint8)
    for _ in range(attempts):
        shot, ok = _browse(exe, url, display, size=size, wait_s=wait_s, settle_s=settle_s,
                           ready=ready)
        if ok:
            break
    out.parent.mkdir(parents=True, exist_ok=True)
    PilImage.fromarray(shot).save(out, optimize=True)
    return shot


def _browse(exe: str, url: str, display: str, *, size: tuple[int, int], wait_s: float,
            settle_s: float, ready: Ready) -> tuple[Image, bool]:
    with browser(exe, url, display, size=size) as opened:
        shot, ok = _settled(display, wait_s, settle_s, ready)
        if opened.proc.poll() is not None:
            raise RuntimeError(f"Chromium exited early (status {opened.proc.returncode})")
    return shot, ok


@dataclass(frozen=True)
class Browser:
    """A running browser: its main process and its profile folder."""

    proc: subprocess.Popen[bytes]
    profile: Path


@contextlib.contextmanager
def browser(exe: str, url: str, display: str, *, size: tuple[int, int] = SCREEN,
            extra: Sequence[str] = ()) -> Iterator[Browser]:
    """A visible Chromium on ``display`` showing ``url`` as an app window, with a fresh
    profile; closed with all its processes, and its profile removed, on exit."""
    profile = Path(tempfile.mkdtemp(prefix="hapdata-chromium-"))
    args = [exe, f"--user-data-dir={profile}", "--no-first-run", "--test-type",
            "--no-default-browser-check", "--disable-extensions", "--noerrdialogs",
            "--disable-session-crashed-bubble", "--disable-features=Translate",
            "--password-store=basic", "--use-gl=angle", "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader", "--window-position=0,0",
            f"--window-size={size[0]},{size[1]}", *extra, f"--app={url}"]
    if os.geteuid() == 0:
        args.insert(1, "--no-sandbox")  # Chromium refuses to run as root otherwise
    env = {**os.environ, "DISPLAY": display}
    # Its own process group: the browser's helpers (GPU, renderers, crash handler) outlive
    # the main process for a moment and write into the profile; stopping only the main
    # process left CI's cleanup racing them ("Directory not empty: 'Default'").
    proc = subprocess.Popen(args, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        yield Browser(proc, profile)
    finally:
        _stop_group(proc)
        _remove_tree(profile)


def _stop_group(proc: subprocess.Popen[bytes], timeout_s: float = 15.0) -> None:
    """Stop ``proc`` and every process of its group (SIGTERM, then SIGKILL)."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, sig)
        deadline = time.monotonic() + timeout_s
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(timeout=timeout_s)
        while time.monotonic() < deadline and _group_alive(proc.pid):
            time.sleep(0.1)
        if not _group_alive(proc.pid):
            return


def _group_alive(pgid: int) -> bool:
    """Whether a live (not zombie) process of group ``pgid`` remains: orphaned helpers are
    reaped by PID 1, which in a container may never do it."""
    proc_fs = Path("/proc")
    if not proc_fs.is_dir():
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return False
        return True
    for stat in proc_fs.glob("[0-9]*/stat"):
        try:
            # The fields after the command's closing parenthesis: state, ppid, pgrp, ...
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        if len(fields) > 2 and int(fields[2]) == pgid and fields[0] != "Z":
            return True
    return False


def _remove_tree(path: Path, attempts: int = 5) -> None:
    """Remove a browser profile; a helper that still writes into it (one not in the group,
    or a zombie's last flush) gets a moment and another try, and a profile that stays is
    left in the temporary folder rather than failing the check that used it."""
    for _ in range(attempts):
        shutil.rmtree(path, ignore_errors=True)
        if not path.exists():
            return
        time.sleep(0.5)


# --- pixels --------------------------------------------------------------------------------

def color_mask(image: Image, color: Rgb, tolerance: int = TOLERANCE) -> npt.NDArray[np.bool_]:
    """Pixels within ``tolerance`` of ``color`` in every channel."""
    diff = np.abs(image.astype(np.int16) - np.array(color, np.int16))
    out: npt.NDArray[np.bool_] = np.all(diff <= tolerance, axis=2)
    return out


@dataclass(frozen=True)
class Box:
    """A rectangle of the screenshot, pixels (``right``/``bottom`` exclusive)."""

    left: int
    top: int
    right: int
    bottom: int

    @property
    def width(self) -> int:
        return self.right - self.left

    @property
    def height(self) -> int:
        return self.bottom - self.top

    def crop(self, image: Image) -> Image:
        return image[self.top:self.bottom, self.left:self.right]

    def pixel(self, x_m: float, y_m: float, half_m: float = 5.0) -> tuple[int, int]:
        """``(column, row)`` of the scene point ``(x_m, y_m)`` in a window of +-half_m."""
        col = self.left + (x_m + half_m) / (2 * half_m) * self.width
        row = self.top + (half_m - y_m) / (2 * half_m) * self.height
        return round(col), round(row)


def grid_boxes(image: Image, *, min_side: int = 60) -> list[Box]:
    """The blocks of free-cell colour (the metre views' 10 m windows), largest first.

    Found per row and column run: a window is a set of rows and columns where the free
    colour dominates; boxes are split where a column gap separates views.
    """
    mask = color_mask(image, FREE, 6)
    boxes: list[Box] = []
    cols = mask.sum(axis=0)
    spans = _runs(cols > min_side // 2)
    for c0, c1 in spans:
        if c1 - c0 < min_side:
            continue
        rows = mask[:, c0:c1].sum(axis=1)
        for r0, r1 in _runs(rows > (c1 - c0) // 4):
            if r1 - r0 >= min_side:
                sub = mask[r0:r1, c0:c1]
                used = np.flatnonzero(sub.any(axis=0))
                boxes.append(Box(c0 + int(used[0]), r0, c0 + int(used[-1]) + 1, r1))
    return sorted(boxes, key=lambda b: -b.width * b.height)


def _runs(flags: npt.NDArray[np.bool_]) -> list[tuple[int, int]]:
    """``[start, end)`` of each run of True."""
    padded = np.concatenate([[False], flags, [False]]).astype(np.int8)
    edges = np.flatnonzero(np.diff(padded))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def colour_near(image: Image, box: Box, points_m: npt.ArrayLike, color: Rgb, *,
                radius_m: float = 0.35, tolerance: int = TOLERANCE) -> float:
    """Share of ``points_m`` (scene frame) with ``color`` within ``radius_m`` of them."""
    pts = np.asarray(points_m, np.float64).reshape(-1, 2)
    if len(pts) == 0:
        return 1.0
    r = max(2, round(radius_m / 10.0 * box.width))
    hits = 0
    for x, y in pts:
        col, row = box.pixel(float(x), float(y))
        patch = image[max(row - r, 0):row + r + 1, max(col - r, 0):col + r + 1]
        hits += bool(patch.size and color_mask(patch, color, tolerance).any())
    return hits / len(pts)


def has_colour(image: Image, color: Rgb, *, min_pixels: int = 30,
               tolerance: int = TOLERANCE) -> bool:
    return int(color_mask(image, color, tolerance).sum()) >= min_pixels


@dataclass
class Checks:
    """Named pass/fail checks of one screenshot, with what was measured."""

    name: str
    results: dict[str, bool] = field(default_factory=dict)
    measured: dict[str, float | str] = field(default_factory=dict)

    def check(self, key: str, ok: bool, value: float | str = "") -> None:
        self.results[key] = bool(ok)
        if value != "":
            self.measured[key] = value

    @property
    def failed(self) -> list[str]:
        return [k for k, ok in self.results.items() if not ok]

    def as_dict(self) -> dict[str, object]:
        return asdict(self) | {"failed": self.failed}


def _along(xy: npt.NDArray[np.float64], count: int = 20) -> npt.NDArray[np.float64]:
    """About ``count`` points of a path inside the window (the edges left out)."""
    inside = xy[(np.abs(xy) < 4.8).all(axis=1)]
    return inside[:: max(1, len(inside) // count)]


def check_scene(image: Image, checks: Checks, episode_file: Path,
                plans: Sequence[tuple[str, Path]] = ()) -> Box | None:
    """The scene view: the grid, the scene's colours where the scene has them, the
    demonstration and each plan in its colour along its path."""
    from hapdata.mcapio import read_episode, read_result

    boxes = grid_boxes(image)
    checks.check("grid found", bool(boxes), len(boxes))
    if not boxes:
        return None
    box = boxes[0]
    checks.measured["grid box"] = f"{box.left},{box.top} {box.width}x{box.height}"
    checks.check("grid whole (square)", 0.9 < box.width / box.height < 1.1,
                 f"{box.width / box.height:.2f}")
    region = box.crop(image).reshape(-1, 3)
    distinct = len(np.unique(region // 16, axis=0))
    checks.check("grid not uniform", distinct >= 6 and float(region.std()) > 4.0,
                 f"{distinct} colours, std {float(region.std()):.1f}")
    episode = read_episode(episode_file, frames=False)
    if episode.scene is not None:
        scene = episode.scene
        if len(scene.people):
            share = colour_near(image, box, scene.people.xy_m, COLOR["person"])
            checks.check("people's colour at the people", share == 1.0, share)
            ahead = scene.people.xy_m + 0.3 * np.column_stack(
                [np.cos(scene.people.yaw_rad), np.sin(scene.people.yaw_rad)])
            share = colour_near(image, box, ahead, COLOR["person_front"], radius_m=0.2)
            checks.check("front triangles ahead of the people (headings)", share == 1.0,
                         share)
        share = colour_near(image, box, [scene.goal.xy_m], COLOR["goal"])
        checks.check("goal's colour at the goal", share == 1.0, share)
    if episode.path is not None:
        share = colour_near(image, box, _along(episode.path.xy_m), COLOR["path"],
                            radius_m=0.15)
        checks.check("demonstration along its path", share >= 0.8, share)
    for k, (name, file) in enumerate(plans):
        result = read_result(file)
        if result.path is None:
            continue
        share = colour_near(image, box, _along(result.path.xy_m), plan_color(k),
                            radius_m=0.15)
        checks.check(f"plan {name} along its path", share >= 0.6, share)
    if episode.scene is not None:
        check_robot(image, checks, box, episode.scene.robot.xy_m)
    if plans:
        check_table(image, checks, box, [name for name, _ in plans])
    return box


def check_robot(image: Image, checks: Checks, box: Box, xy_m: npt.ArrayLike) -> None:
    """The robot at the slot's start: its colour (used by nothing else) all round its
    footprint, enough of it to see (a ring of the footprint's radius, 3 points wide)."""
    from hapdata.inspect.episode import ROBOT_RADIUS_M

    centre = np.asarray(xy_m, np.float64).reshape(2)
    angles = np.linspace(0.0, 2 * np.pi, 12, endpoint=False)
    ring = centre + ROBOT_RADIUS_M * np.column_stack([np.cos(angles), np.sin(angles)])
    share = colour_near(image, box, ring, COLOR["robot"], radius_m=0.08)
    checks.check("robot's footprint round its position", share >= 0.9, share)
    pixels = int(color_mask(box.crop(image), COLOR["robot"]).sum())
    checks.check("robot drawn large enough to see", pixels >= 60, pixels)


def _swatches(region: Image, color: Rgb) -> list[tuple[int, int]]:
    """``(left, top)`` of each square block of ``color`` in ``region`` with text (a name)
    just right of it."""
    from hapdata.inspect.chart import TEXT

    mask = color_mask(region, color, 10)
    rows = np.flatnonzero(mask.sum(axis=1) >= 4)
    found = []
    for r0, r1 in _runs(np.isin(np.arange(region.shape[0]), rows)):
        if r1 - r0 < 4:
            continue
        for c0, c1 in _runs(np.asarray(mask[r0:r1].any(axis=0), bool)):
            text = color_mask(region[r0:r1, c1:c1 + 12 * (r1 - r0)], TEXT, 60)
            if abs((c1 - c0) - (r1 - r0)) <= 3 and text.sum() >= 10:
                found.append((c0, r0))
    return found


def table_rows(image: Image, box: Box, names: Sequence[str]) -> list[bool]:
    """For each approach, whether the plan table (in the row of views below the scene view,
    ``box`` its window) has its row: a square swatch of its colour with text (its name)
    right of it, the swatches of all rows one above the other in one column (which tells
    the table from the cost chart's legend, whose swatches sit side by side)."""
    region = image[box.bottom:]
    found = [_swatches(region, plan_color(k)) for k in range(len(names))]
    lefts = [left for spots in found for left, _ in spots]
    if not lefts:
        return [False] * len(names)

    def near(spots: list[tuple[int, int]], left: int) -> bool:
        return any(abs(x - left) <= 3 for x, _ in spots)

    column = max(lefts, key=lambda left: sum(near(spots, left) for spots in found))
    return [near(spots, column) for spots in found]


def check_table(image: Image, checks: Checks, box: Box, names: Sequence[str]) -> None:
    """The plan table under the scene view: a row per approach headed by a swatch of its
    colour with its name (text) right of the swatch (:func:`table_rows`)."""
    for name, ok in zip(names, table_rows(image, box, names), strict=True):
        checks.check(f"table row named {name} with its colour", ok)


def _linear(channel: int) -> float:
    c = channel / 255.0
    return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4


def _srgb(linear: float) -> int:
    c = linear * 12.92 if linear <= 0.0031308 else 1.055 * linear ** (1 / 2.4) - 0.055
    return round(255 * c)


def half_over(top: Rgb, under: Rgb) -> Rgb:
    """``top`` at half opacity over ``under`` as the viewer blends them: in linear light
    (measured: the label's white over the free cells shows (181, 181, 182), not the sRGB
    average (135, 137, 144))."""
    a, b, c = (_srgb((_linear(t) + _linear(u)) / 2) for t, u in zip(top, under, strict=True))
    return a, b, c


def check_pixels(image: Image, checks: Checks, episode_file: Path) -> None:
    """The pixel tab: the input image whole, and the label over it at half opacity (the
    path's cells a blend of the label's colour and the input's)."""
    from hapdata.inspect.episode import label_points
    from hapdata.inspect.palette import class_ids
    from hapdata.mcapio import read_episode

    boxes = grid_boxes(image)
    checks.check("pixel image found", bool(boxes), len(boxes))
    if not boxes:
        return
    box = boxes[0]
    checks.check("pixel image whole (square)", 0.9 < box.width / box.height < 1.1,
                 f"{box.width / box.height:.2f}")
    episode = read_episode(episode_file, frames=False)
    ids = class_ids(episode.label_grid, episode.style)
    cells = label_points(ids, episode.grid)
    checks.check("label has path cells", len(cells) > 0, len(cells))
    blend = half_over(COLOR["path"], FREE)
    # At each label cell's own pixel, the blend exactly: not a nearby shade (the anti-aliased
    # edge of the demonstration's white line in the scene view has every grey near it).
    centres = [box.pixel(float(x), float(y)) for x, y in _along(cells, 60)]
    hits = [bool(color_mask(image[row:row + 1, col:col + 1], blend, 8).all())
            for col, row in centres]
    share = sum(hits) / max(len(hits), 1)
    checks.check("label over the input at half opacity", share >= 0.7, share)
    off_path = color_mask(box.crop(image), blend, 20).mean()
    checks.check("input visible through the label (not covered)", off_path < 0.2,
                 f"{off_path:.3f}")


def dots(mask: npt.NDArray[np.bool_], *, largest: int = 120) -> int:
    """Connected blobs (8-neighbours) of ``mask`` of at most ``largest`` pixels: marks, not
    lines (a path or a curve is one long blob, a legend swatch one square)."""
    todo = {(int(r), int(c)) for r, c in zip(*np.nonzero(mask), strict=True)}
    count = 0
    while todo:
        stack = [todo.pop()]
        size = 0
        while stack:
            r, c = stack.pop()
            size += 1
            for dr in (-1, 0, 1):
                for dc in (-1, 0, 1):
                    n = (r + dr, c + dc)
                    if n in todo:
                        todo.remove(n)
                        stack.append(n)
        count += size <= largest
    return count


def check_per_episode(image: Image, checks: Checks, names: Sequence[str],
                      episodes: int) -> None:
    """The per-episode tab: every approach's marks in its colour, a dot per panel and
    episode (six panels; with many episodes some dots touch, so at least half of them, up
    to 50 episodes' worth counted)."""
    for k, name in enumerate(names):
        found = dots(color_mask(image, plan_color(k), 12))
        checks.check(f"per-episode marks of {name}", found >= 3 * min(episodes, 50), found)


def _levels(image: Image, row: int, left: int, right: int) -> npt.NDArray[np.float64]:
    segment = image[row, left:right].astype(np.float64)
    out: npt.NDArray[np.float64] = segment.mean(axis=1)
    return out


def is_colour_bar(image: Image, row: int, left: int, right: int) -> bool:
    """Whether ``row`` holds a prediction colour bar spanning ``[left, right)``: grey levels
    rising from black at its left end to white at its right end."""
    if not (0 <= row < image.shape[0]) or right - left < 20:
        return False
    inner = image[row, left + 2:right - 2].astype(np.int16)
    level = inner.mean(axis=1)
    return bool((np.ptp(inner, axis=1) <= 3).mean() > 0.95 and level[:3].mean() < 40
                and level[-3:].mean() > 215 and (np.diff(level) >= -2).mean() > 0.97)


def bar_below(image: Image, left: int, right: int, top: int, bottom: int) -> int | None:
    """The first row in ``[top, bottom)`` with a colour bar spanning ``[left, right)``."""
    for row in range(max(top, 0), min(bottom, image.shape[0])):
        if is_colour_bar(image, row, left, right):
            return row
    return None


def title_strips(image: Image, box: Box) -> list[tuple[int, int]]:
    """``[left, right)`` of every episode title strip level with the one above ``box``
    (the scene view's window): the top-row metre views show the same window at the same
    scale, each with its title, so these are the windows' columns."""
    from hapdata.inspect.chart import BACKGROUND

    px_per_m = box.width / 10.0
    row = box.top - round(px_per_m * (TITLE_GAP_M + TITLE_HEIGHT_M)) + 2
    if row < 0:
        return []
    mask = color_mask(image[row:row + 1], BACKGROUND, 4)[0]
    runs = _runs(mask)
    merged: list[tuple[int, int]] = []
    for a, b in runs:  # a few pixels of something else (a glyph's tail) do not split it
        if merged and a - merged[-1][1] <= 4:
            merged[-1] = (merged[-1][0], b)
        else:
            merged.append((a, b))
    return [(a, b) for a, b in merged if 0.9 * box.width <= b - a <= 1.05 * box.width]


def _check_window(image: Image, checks: Checks, k: int, window: Box) -> None:
    grey = window.crop(image).astype(np.int16)
    neutral = np.ptp(grey, axis=2) <= 3
    levels = grey.mean(axis=2)[neutral]
    low, high = (np.percentile(levels, (2, 99.5)) if levels.size else (0.0, 0.0))
    checks.check(f"prediction {k} scaled to its range", high - low > 120 and high > 200,
                 f"grey levels {low:.0f}..{high:.0f}")


def check_prediction(image: Image, checks: Checks, box: Box, count: int = 1) -> None:
    """The prediction views beside the scene view (``box`` its window): found by their
    titles, each with its colour bar right under it, and scaled to its range (grey levels
    spanning most of black to white, where a fixed 0..1 map of a weak prediction is one
    dark colour)."""
    columns = [(a, b) for a, b in title_strips(image, box) if a > box.right]
    checks.check("prediction views beside the scene view", len(columns) >= count,
                 len(columns))
    for k, (left, right) in enumerate(columns[:count]):
        window = Box(left, box.top, right, box.bottom)
        row = bar_below(image, left, right, box.bottom, box.bottom + box.height // 8)
        checks.check(f"prediction {k} colour bar under it", row is not None)
        _check_window(image, checks, k, window)


def check_run(image: Image, checks: Checks, samples: int) -> None:
    """A training run's tab: both curves drawn, the sample grids whole (square)."""
    for part, color in CURVE_COLORS.items():
        checks.check(f"curve {part} drawn", has_colour(image, color, min_pixels=40,
                                                       tolerance=25))
    boxes = grid_boxes(image, min_side=40)
    checks.check("sample input grids shown", len(boxes) >= samples, len(boxes))
    ratios = [b.width / b.height for b in boxes]
    checks.check("sample grids not cropped", bool(ratios) and all(0.9 < r < 1.1
                                                                  for r in ratios),
                 ", ".join(f"{r:.2f}" for r in ratios))
    for k, box in enumerate(sorted(boxes[:samples], key=lambda b: b.left)):
        # The sample's prediction is the view below its input, at the same scale: its
        # colour bar spans the same columns.
        row = bar_below(image, box.left, box.right, box.bottom, image.shape[0])
        checks.check(f"prediction {k} colour bar", row is not None)
        if row is not None:
            gap = round(box.width * LEGEND_GAP_M / 10.0)
            _check_window(image, checks, k, Box(box.left, row - gap - box.height, box.right,
                                                row - gap))


# --- the three screenshots -----------------------------------------------------------------

@dataclass(frozen=True)
class Shot:
    """One screenshot to take: what to serve, and what to check."""

    name: str
    paths: tuple[Path, ...]
    episode: Path | None = None
    """The first slot's episode (the scene checked), or None for a training run alone."""
    plans: tuple[tuple[str, Path], ...] = ()
    """The first slot's results, in the recording's colour order."""
    predictions: int = 0
    """Prediction views expected in the default layout."""
    samples: int = 0
    """Sample predictions of the run (for a run alone)."""
    opening: str = "scene"
    """What the layout opens on (``hapdata inspect --open``): ``scene``, ``pixels``,
    ``per-episode``, ``run``."""
    episodes: int = 1
    """Episode slots in the recording (the per-episode tab's marks)."""


def check(shot: Shot, image: Image) -> Checks:
    """Every check of ``shot`` on ``image``."""
    checks = Checks(shot.name)
    if shot.episode is None:
        check_run(image, checks, shot.samples)
    elif shot.opening == "pixels":
        check_pixels(image, checks, shot.episode)
    elif shot.opening == "per-episode":
        check_per_episode(image, checks, [n for n, _ in shot.plans], shot.episodes)
    else:
        box = check_scene(image, checks, shot.episode, shot.plans)
        if shot.predictions and box is not None:
            check_prediction(image, checks, box, shot.predictions)
    return checks


def take(shot: Shot, display: str, out_dir: Path, wait_s: float) -> Checks:
    """Serve ``shot``, screenshot it to ``out_dir/<name>.png`` once its checks pass (or
    the wait is over) and the screen is still, and check it.

    Waiting for the checks, not for the first sign of the layout: the layout goes first
    (before the data), so a screen with the grid alone can be still for seconds while the
    plans, the table and the charts are on their way."""

    def ready(image: Image) -> bool:
        return not check(shot, image).failed

    with served(shot.paths, ["--open", shot.opening]) as url:
        image = screenshot(url, display, out_dir / f"{shot.name}.png", wait_s=wait_s,
                           ready=ready)
    return check(shot, image)


def plan_slots_of(paths: Sequence[Path]) -> list[object]:
    """The slots ``hapdata inspect`` makes of ``paths``."""
    from hapdata.inspect.sources import find_sources, plan_slots

    return list(plan_slots(find_sources(paths)))


def _first_slot(paths: Sequence[Path]) -> tuple[Path, tuple[tuple[str, Path], ...], int]:
    from hapdata.inspect.sources import find_sources, plan_slots
    from hapdata.mcapio import read_result

    slot = plan_slots(find_sources(paths))[0]
    assert slot.episode is not None
    plans = tuple((r.name, r.path) for r in slot.results)
    predictions = sum(read_result(r.path).prediction is not None for r in slot.results)
    return slot.episode.path, plans, predictions


def real_episode(shared: Path, model: Path, work: Path) -> tuple[Path, Path] | None:
    """A real teleoperated bag (sc5: a stamp repeated on 40 % of the frames) ingested, and
    its FCN+RRT* plan with ``model``; None without the shared data."""
    bag = shared / "upo_real_trajs" / "bags" / REAL_BAG
    if not bag.is_file():
        return None
    episode = work / "real" / (bag.stem + ".mcap")
    result = work / "real-results" / (bag.stem + ".mcap")
    if not episode.is_file():
        subprocess.run([*hapdata_command(), "ingest", "rosbag", str(bag), "-o",
                        str(episode.parent), "--workers", "1"], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    if not result.is_file():
        subprocess.run([*hapdata_command(), "plan", str(episode), "-o", str(result.parent),
                        "--model", str(model), "--workers", "1", "--time", "1.0"],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return episode, result


REAL_BAG = "sc5-2017-08-16_12:36:38.bag"


def demo_shots(demo: Path, shared: Path | None = None) -> list[Shot]:
    """The demo's recording (its paths, as its ``recording`` step logged them), an episode
    with its results (a real bag planned with the demo's model when ``shared`` has it, else
    the demo's first episode with its FCN plan) and the demo's training run."""
    record = json.loads((demo / "steps" / "recording.json").read_text())
    paths = tuple(Path(p) for p in record["params"]["paths"])
    model = paths[-1]
    episode, plans, predictions = _first_slot(paths[:-1])
    slots = len(plan_slots_of(paths[:-1]))
    shots = [Shot("demo", paths, episode, plans, predictions, episodes=slots),
             Shot("per-episode", paths, episode, plans, opening="per-episode",
                  episodes=slots)]
    real = real_episode(shared, model, demo.parent / f"{demo.name}-real") if shared else None
    if real is not None:
        shots.append(Shot("episode-results", real, real[0],
                          (("rrtstar_prediction_bias70", real[1]),), 1))
        shots.append(Shot("pixels", real, real[0], opening="pixels"))
    else:
        fcn = tuple((n, f) for n, f in plans if "prediction" in n)
        shots.append(Shot("episode-results", (episode, *(f for _, f in fcn)), episode, fcn,
                          len(fcn)))
        shots.append(Shot("pixels", (episode,), episode, opening="pixels"))
    config = json.loads((model / "config.json").read_text())
    # A run records its dataset relative to the run folder (hapdata.references).
    dataset = Path(resolve_entry(config["config"]["data"]["dataset_dir"], model))
    samples = min(3, len(_test_ids(dataset, config["config"]["data"]["split"])))
    shots.append(Shot("training-run", (model,), samples=samples))
    return shots


def _test_ids(dataset: Path, split: str) -> list[str]:
    data = json.loads((dataset / "splits" / f"{split}.json").read_text())
    parts = data.get("parts", {})
    return list(parts.get("test") or parts.get("val") or [])


def ensure_demo(demo: Path, size: str = "tiny") -> Path:
    """A ``hapdata demo`` folder (made when it has no recording step yet)."""
    if not (demo / "steps" / "recording.json").is_file():
        subprocess.run([*hapdata_command(), "demo", "-o", str(demo), "--size", size],
                       check=True, stdout=subprocess.DEVNULL)
    return demo


def run_shots(shots: Sequence[Shot], out_dir: Path, wait_s: float = DEFAULT_WAIT_S
              ) -> list[Checks]:
    """Take every shot on one virtual display; write ``checks.json`` next to the PNGs."""
    out_dir.mkdir(parents=True, exist_ok=True)
    with virtual_display() as display:
        results = [take(shot, display, out_dir, wait_s) for shot in shots]
    (out_dir / "checks.json").write_text(json.dumps([c.as_dict() for c in results],
                                                    indent=2) + "\n")
    return results


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    parser.add_argument("--out", type=Path, required=True, help="folder for the PNGs")
    parser.add_argument("--demo", type=Path, default=None,
                        help="a hapdata demo folder (default: a tiny one, made in --out)")
    parser.add_argument("--shared", type=Path, default=SHARED_DATA,
                        help="the shared data (a real bag for the episode shot)")
    parser.add_argument("--wait", type=float, default=DEFAULT_WAIT_S, help="seconds")
    parser.add_argument("--only", default="", help="comma-separated shot names")
    parser.add_argument("--paths", nargs="+", type=Path, default=None,
                        help="just screenshot `hapdata inspect PATHS --web` (no checks)")
    parser.add_argument("--open", default="scene", dest="opening",
                        help="with --paths: what the layout opens on (hapdata inspect --open)")
    parser.add_argument("--name", default="paths", help="with --paths: the PNG's name")
    args = parser.parse_args(argv)
    missing = missing_tools()
    if missing:
        print(f"cannot take screenshots: missing {missing}", file=sys.stderr)
        return 2
    if args.paths:
        with virtual_display() as display, \
                served(args.paths, ["--open", args.opening, "--server-memory", "8GiB"]) as url:
            screenshot(url, display, args.out / f"{args.name}.png", wait_s=args.wait)
        return 0
    demo = ensure_demo(args.demo or args.out / "demo")
    shots = demo_shots(demo, args.shared if args.shared.is_dir() else None)
    if args.only:
        shots = [s for s in shots if s.name in args.only.split(",")]
    status = 0
    for checks in run_shots(shots, args.out, args.wait):
        for key, ok in checks.results.items():
            value = checks.measured.get(key, "")
            print(f"{checks.name}: {'ok  ' if ok else 'FAIL'} {key} {value}")
        status |= bool(checks.failed)
    return status


if __name__ == "__main__":
    sys.exit(main())
