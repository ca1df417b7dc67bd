"""Small line charts drawn into PNG images: :func:`line_chart`.

Rerun's time-series views plot against the timeline selected in the time panel, so a curve
that is not a function of the recording's time (a planner's best cost against its own
planning time, a training run's loss per epoch in a recording that opens on episode time)
is empty in them until the user switches timelines. These charts are pictures instead,
static or logged at an episode's slot, readable on any timeline: axes with ticks and units,
one colour per series and a legend. Pillow draws them in a few milliseconds (matplotlib
took ~0.3 s a figure here: too slow for a chart per episode of a folder).
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache

import numpy as np
import numpy.typing as npt
from PIL import Image, ImageDraw, ImageFont

Rgb = tuple[int, int, int]

BACKGROUND: Rgb = (24, 26, 31)
AXES: Rgb = (150, 150, 160)
TEXT: Rgb = (225, 225, 230)
GRIDLINE: Rgb = (50, 53, 60)


@dataclass(frozen=True)
class Series:
    """One curve: points ``(x, y)`` (non-finite ones are left out, breaking the line)."""

    name: str
    x: npt.ArrayLike
    y: npt.ArrayLike
    color: Rgb
    step: bool = False
    """Draw as a step curve: each value holds until the next x (``where='post'``)."""
    until: float | None = None
    """With ``step``: the last value holds until this x."""
    markers: bool = False
    """Draw each point as a dot (a per-episode chart), no line between them."""
    offset: float = 0.0
    """Added to every x (markers of several series side by side at one x)."""
    marker_px: float = 3.5
    """Radius of a marker, pixels."""


@cache
def _font(size: int) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    return ImageFont.load_default(size=size)


def nice_ticks(lo: float, hi: float, count: int = 5) -> list[float]:
    """About ``count`` round tick values covering ``[lo, hi]``."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return []
    if hi <= lo:
        hi = lo + (abs(lo) or 1.0)
    raw = (hi - lo) / max(count - 1, 1)
    mag = 10 ** math.floor(math.log10(raw))
    step = next(m * mag for m in (1, 2, 2.5, 5, 10) if m * mag >= raw)
    first = math.floor(lo / step) * step
    ticks = []
    k = 0
    while first + k * step <= hi + step * 1e-9:
        ticks.append(round(first + k * step, 12))
        k += 1
    if ticks and ticks[0] < lo - step * 1e-9:
        ticks = ticks[1:] if len(ticks) > 2 else ticks
    return ticks


def tick_label(value: float) -> str:
    """A short label: ``0.003``, ``1.5``, ``20k``, ``1e-05``."""
    if value == 0:
        return "0"
    a = abs(value)
    if a >= 10_000:
        return f"{value / 1000:g}k"
    if a < 1e-3:
        return f"{value:.0e}"
    return f"{value:.4g}"


def _points(series: Series) -> tuple[np.ndarray, np.ndarray]:
    x = np.asarray(series.x, np.float64).reshape(-1)
    y = np.asarray(series.y, np.float64).reshape(-1)
    if series.step and len(x):
        end = series.until if series.until is not None and series.until > x[-1] else x[-1]
        xs = np.repeat(x, 2)[1:]
        ys = np.repeat(y, 2)[:-1]
        x, y = np.append(xs, end), np.append(ys, y[-1])
    return x, y


def line_chart(series: Sequence[Series], *, title: str, x_label: str, y_label: str,
               size: tuple[int, int] = (560, 340), log_y: bool = False) -> bytes:
    """A PNG of ``series`` against shared axes (``log_y``: a log-scale y axis)."""
    return png(draw_chart(series, title=title, x_label=x_label, y_label=y_label, size=size,
                          log_y=log_y))


def side_by_side(charts: Sequence[Image.Image]) -> bytes:
    """A PNG of ``charts`` in a row (small multiples, each with its own y axis)."""
    return png(in_a_row(charts))


def in_a_row(charts: Sequence[Image.Image]) -> Image.Image:
    """``charts`` side by side, top-aligned."""
    height = max(c.height for c in charts)
    out = Image.new("RGB", (sum(c.width for c in charts), height), BACKGROUND)
    x = 0
    for c in charts:
        out.paste(c, (x, 0))
        x += c.width
    return out


def draw_chart(series: Sequence[Series], *, title: str, x_label: str, y_label: str,
               size: tuple[int, int] = (560, 340), log_y: bool = False,
               legend: bool = True, x_integer: bool = False,
               y_from_zero: bool = False) -> Image.Image:
    """The chart of :func:`line_chart`, as an image. ``legend=False`` leaves the legend out
    (drawn apart, :func:`legend_strip`); ``x_integer``: whole-number x ticks and the x range
    padded by half a step (an episode index); ``y_from_zero``: the y axis starts at 0 (a
    distance, a speed)."""
    width, height = size
    img = Image.new("RGB", size, BACKGROUND)
    draw = ImageDraw.Draw(img)
    small, normal = _font(13), _font(14)
    curves = [_points(s) for s in series]
    xs = np.concatenate([c[0] + s.offset for s, c in zip(series, curves, strict=True)]) \
        if curves else np.zeros(0)
    ys = np.concatenate([c[1] for c in curves]) if curves else np.zeros(0)
    ok = np.isfinite(xs) & np.isfinite(ys)
    if log_y:
        ok &= ys > 0
    draw.text((8, 6), title, fill=TEXT, font=normal)
    if not ok.any():
        draw.text((64, height // 2), "no data", fill=TEXT, font=normal)
        return img
    x_lo, x_hi = float(xs[ok].min()), float(xs[ok].max())
    if x_integer:
        x_lo, x_hi = math.floor(x_lo + 0.5) - 0.5, math.floor(x_hi + 0.5) + 0.5
    y_vals = np.log10(ys[ok]) if log_y else ys[ok]
    y_lo, y_hi = float(y_vals.min()), float(y_vals.max())
    pad = (y_hi - y_lo) * 0.06 or (abs(y_hi) * 0.1 or 1.0)
    y_lo, y_hi = y_lo - pad, y_hi + pad
    if y_from_zero and not log_y:
        y_lo = min(0.0, y_lo + pad)
    if x_hi <= x_lo:
        x_lo, x_hi = x_lo - 0.5, x_hi + 0.5
    y_ticks = ([10.0 ** e for e in range(math.floor(y_lo), math.ceil(y_hi) + 1)]
               if log_y else nice_ticks(y_lo, y_hi))
    y_ticks = [t for t in y_ticks if y_lo <= (math.log10(t) if log_y else t) <= y_hi]
    labels = [tick_label(t) for t in y_ticks]
    # The left margin holds the rotated axis title (16 px) and the widest tick label, so
    # neither overprints the other.
    widest = max((draw.textlength(label, font=small) for label in labels), default=0.0)
    left = int(2 + 16 + 6 + widest + 6)
    right, top, bottom = width - 12, 30, height - 40

    def px(x: float) -> float:
        return left + (x - x_lo) / (x_hi - x_lo) * (right - left)

    def py(y: float) -> float:
        v = math.log10(y) if log_y else y
        return bottom - (v - y_lo) / (y_hi - y_lo) * (bottom - top)

    for t, label in zip(y_ticks, labels, strict=True):
        y = py(t)
        draw.line([(left, y), (right, y)], fill=GRIDLINE)
        w = draw.textlength(label, font=small)
        draw.text((left - 6 - w, y - 7), label, fill=TEXT, font=small)
    x_ticks = nice_ticks(x_lo, x_hi, 6)
    if x_integer:
        x_ticks = [t for t in x_ticks if float(t).is_integer()] or [round((x_lo + x_hi) / 2)]
    for t in x_ticks:
        if not x_lo <= t <= x_hi:
            continue
        x = px(t)
        draw.line([(x, bottom), (x, bottom + 4)], fill=AXES)
        label = tick_label(t)
        w = draw.textlength(label, font=small)
        draw.text((x - w / 2, bottom + 6), label, fill=TEXT, font=small)
    draw.rectangle([(left, top), (right, bottom)], outline=AXES)
    w = draw.textlength(x_label, font=small)
    draw.text(((left + right) / 2 - w / 2, height - 18), x_label, fill=TEXT, font=small)
    label_img = Image.new("RGB", (int(draw.textlength(y_label, font=small)) + 4, 16),
                          BACKGROUND)
    ImageDraw.Draw(label_img).text((2, 1), y_label, fill=TEXT, font=small)
    rotated = label_img.rotate(90, expand=True)
    img.paste(rotated, (2, max(top, (top + bottom) // 2 - rotated.height // 2)))

    for s, (cx_raw, cy_all) in zip(series, curves, strict=True):
        cx_all = cx_raw + s.offset
        good = np.isfinite(cx_all) & np.isfinite(cy_all)
        if log_y:
            good &= cy_all > 0
        if s.markers:
            for i in np.flatnonzero(good):
                cx, cy = px(float(cx_all[i])), py(float(cy_all[i]))
                r = s.marker_px
                draw.ellipse([(cx - r, cy - r), (cx + r, cy + r)], fill=s.color)
            continue
        for a, b in _runs(good):
            pts = [(px(float(cx_all[i])), py(float(cy_all[i]))) for i in range(a, b)]
            if len(pts) == 1:
                cx, cy = pts[0]
                draw.ellipse([(cx - 2.5, cy - 2.5), (cx + 2.5, cy + 2.5)], fill=s.color)
            else:
                draw.line(pts, fill=s.color, width=2, joint="curve")
    if legend:
        _legend(draw, series, right, top, small)
    return img


def legend_strip(entries: Sequence[tuple[str, Rgb]], *, width: int, size: int = 14
                 ) -> Image.Image:
    """A legend apart from the charts it explains: a colour swatch and a name per entry, in
    rows that fill ``width``."""
    font = _font(size)
    probe = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    cells = [int(probe.textlength(name, font=font)) + 40 for name, _ in entries]
    rows: list[list[int]] = [[]]
    used = 8
    for k, cell in enumerate(cells):
        if rows[-1] and used + cell > width:
            rows.append([])
            used = 8
        rows[-1].append(k)
        used += cell
    line = size + 10
    img = Image.new("RGB", (width, line * len(rows) + 6), BACKGROUND)
    draw = ImageDraw.Draw(img)
    for r, row in enumerate(rows):
        x, y = 8, 4 + r * line
        for k in row:
            name, color = entries[k]
            draw.rectangle([(x, y + 2), (x + size, y + 2 + size)], fill=color)
            draw.text((x + size + 6, y + 1), name, fill=TEXT, font=font)
            x += cells[k]
    return img


def stacked(images: Sequence[Image.Image]) -> Image.Image:
    """``images`` one above the other, left-aligned."""
    out = Image.new("RGB", (max(i.width for i in images), sum(i.height for i in images)),
                    BACKGROUND)
    y = 0
    for image in images:
        out.paste(image, (0, y))
        y += image.height
    return out


def grid_of(images: Sequence[Image.Image], columns: int) -> Image.Image:
    """``images`` (of one size) in rows of ``columns``."""
    w, h = images[0].size
    rows = -(-len(images) // columns)
    out = Image.new("RGB", (w * columns, h * rows), BACKGROUND)
    for k, image in enumerate(images):
        out.paste(image, ((k % columns) * w, (k // columns) * h))
    return out


Cell = tuple[str, Rgb | None]
"""A table cell: its text and, for a row's name, the colour of its swatch."""


def draw_table(title: str, header: Sequence[str], rows: Sequence[Sequence[Cell]], *,
               size: int = 15) -> Image.Image:
    """A table as a picture: ``header`` over ``rows``, the first column left-aligned (with
    a colour swatch where its cell has a colour), the others right-aligned numbers."""
    font, bold = _font(size), _font(size + 1)
    probe = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    swatch = size + 6
    widths = []
    for c in range(len(header)):
        texts = [header[c], *(row[c][0] for row in rows)]
        extra = swatch if c == 0 else 0
        widths.append(int(max(probe.textlength(t, font=font) for t in texts)) + 18 + extra)
    line = size + 12
    top = size + 16
    width = sum(widths) + 8
    img = Image.new("RGB", (width, top + line * (len(rows) + 1) + 6), BACKGROUND)
    draw = ImageDraw.Draw(img)
    draw.text((6, 4), title, fill=TEXT, font=bold)

    def put(c: int, x: int, y: int, text: str, color: Rgb | None) -> None:
        if c == 0:
            if color is not None:
                draw.rectangle([(x + 4, y + 3), (x + 4 + size, y + 3 + size)], fill=color)
            draw.text((x + 4 + swatch, y + 2), text, fill=TEXT, font=font)
        else:
            w = draw.textlength(text, font=font)
            draw.text((x + widths[c] - 8 - w, y + 2), text, fill=TEXT, font=font)

    x = 4
    for c, text in enumerate(header):
        put(c, x, top, text, None)
        x += widths[c]
    draw.line([(4, top + line - 2), (width - 4, top + line - 2)], fill=AXES)
    for r, row in enumerate(rows):
        y = top + line * (r + 1)
        if r % 2:
            draw.rectangle([(4, y), (width - 4, y + line - 1)], fill=GRIDLINE)
        x = 4
        for c, (text, color) in enumerate(row):
            put(c, x, y, text, color)
            x += widths[c]
    return img


def _legend(draw: ImageDraw.ImageDraw, series: Sequence[Series], right: int, top: int,
            font: ImageFont.FreeTypeFont | ImageFont.ImageFont) -> None:
    names = [s.name for s in series if s.name]
    if not names:
        return
    w = max(draw.textlength(n, font=font) for n in names) + 30
    x0, y0 = right - w - 6, top + 6
    draw.rectangle([(x0, y0), (right - 6, y0 + 16 * len(names) + 6)], fill=BACKGROUND,
                   outline=GRIDLINE)
    for k, s in enumerate(s for s in series if s.name):
        y = y0 + 4 + 16 * k
        draw.line([(x0 + 6, y + 8), (x0 + 22, y + 8)], fill=s.color, width=3)
        draw.text((x0 + 26, y + 1), s.name, fill=TEXT, font=font)


def _runs(flags: np.ndarray) -> list[tuple[int, int]]:
    padded = np.concatenate([[False], flags, [False]]).astype(np.int8)
    edges = np.flatnonzero(np.diff(padded))
    return [(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def png(img: Image.Image) -> bytes:
    """``img`` encoded as PNG."""
    buf = io.BytesIO()
    img.save(buf, format="PNG", optimize=False, compress_level=6)
    return buf.getvalue()


def text_strip(text: str, *, width: int = 400, height: int = 22, size: int = 15,
               color: Rgb = TEXT) -> np.ndarray:
    """``(height, width, 4)`` RGBA: ``text`` on the chart background, left-aligned, cut
    to fit (a name drawn in a metre view as a grid map, readable on any theme)."""
    img = Image.new("RGBA", (width, height), (*BACKGROUND, 255))
    draw = ImageDraw.Draw(img)
    font = _font(size)
    while text and draw.textlength(text, font=font) > width - 8:
        text = text[:-2] + "…"
    draw.text((4, (height - size) / 2 - 1), text, fill=color, font=font)
    return np.asarray(img, np.uint8).copy()


def colour_bar(colors: np.ndarray, labels: Sequence[str], *, width: int = 400,
               height: int = 46, size: int = 21) -> np.ndarray:
    """``(height, width, 4)`` RGBA: a colour bar (``colors``: ``(N, 3)`` from low to
    high) over a row of ``labels`` spread from its left end to its right end."""
    img = Image.new("RGBA", (width, height), (*BACKGROUND, 255))
    draw = ImageDraw.Draw(img)
    bar = np.asarray(colors, np.uint8).reshape(-1, 3)
    steps = np.linspace(0, len(bar) - 1, width).round().astype(int)
    strip = np.repeat(bar[steps][None], 14, axis=0)
    img.paste(Image.fromarray(strip, "RGB"), (0, 0))
    font = _font(size)
    n = len(labels)
    for k, label in enumerate(labels):
        w = draw.textlength(label, font=font)
        x = 2 if k == 0 else width - w - 2 if k == n - 1 else (width - w) * k / (n - 1)
        draw.text((x, 17), label, fill=TEXT, font=font)
    return np.asarray(img, np.uint8).copy()
