"""The colours, the per-episode charts and the plan table: checked on their pixels."""

from __future__ import annotations

import io
import itertools
import math

import numpy as np
import pytest
from PIL import Image

from hapdata.inspect.chart import draw_table
from hapdata.inspect.overview import PANELS, EpisodeRow, episodes_markdown, per_episode_chart
from hapdata.inspect.palette import (
    CLASS_ID,
    CLASSES,
    COLOR,
    PLAN_COLORS,
    class_rgba,
    label_overlay,
    plan_color,
)

TOLERANCE = 40
"""The screenshot test's per-channel tolerance: colours closer than this in every channel
would be taken for one another."""


def _apart(a: tuple[int, int, int], b: tuple[int, int, int]) -> bool:
    return max(abs(x - y) for x, y in zip(a, b, strict=True)) > TOLERANCE


def test_approach_colours_apart_from_each_other_and_the_classes() -> None:
    for a, b in itertools.combinations(PLAN_COLORS, 2):
        assert _apart(a, b), (a, b)
    for plan, cls in itertools.product(PLAN_COLORS, CLASSES):
        if cls.name != "planned_path":  # (its colour is the first approach's)
            assert _apart(plan, cls.color), (plan, cls.name)
    # The robot's colour is used by nothing else: no approach, no other class.
    assert all(_apart(COLOR["robot"], c.color) for c in CLASSES if c.name != "robot")


def test_label_overlay_is_transparent_off_the_path() -> None:
    ids = np.full((4, 4), CLASS_ID["free"], np.uint8)
    ids[1, :] = CLASS_ID["path"]
    rgba = class_rgba(label_overlay(ids))
    assert (rgba[1, :, 3] == 255).all()
    assert tuple(rgba[1, 0, :3]) == COLOR["path"]
    assert (np.delete(rgba, 1, axis=0)[..., 3] == 0).all()


def _rows(n: int, approaches: int) -> list[EpisodeRow]:
    rng = np.random.default_rng(n)
    return [EpisodeRow(i, f"ep-{i}", {f"a{k}": {key: float(rng.uniform(0.1, 2.0))
                                                 for key, _ in PANELS}
                                      for k in range(approaches)}) for i in range(n)]


@pytest.mark.parametrize("episodes", [1, 50])
def test_per_episode_chart_has_every_approach_at_every_episode(episodes: int) -> None:
    """One panel per quantity, a mark per episode and approach in the approach's colour
    (at 1 episode and at 50), a legend under the panels."""
    approaches = [(f"a{k}", plan_color(k)) for k in range(8)]
    image = np.asarray(Image.open(io.BytesIO(per_episode_chart(_rows(episodes, 8),
                                                               approaches))).convert("RGB"))
    legend_top = image.shape[0] - 40
    for k, (_, color) in enumerate(approaches):
        mask = np.all(np.abs(image.astype(int) - color) <= 2, axis=2)
        marks = int(mask[:legend_top].sum())
        # A mark is a disc of 2-3.5 pixels' radius: some of each survive the overlaps.
        assert marks >= 6 * min(episodes, 20) * 4, (k, marks)
        assert mask[legend_top:].sum() >= 100  # its swatch in the legend
    # A missing value leaves a gap, not a mark at 0.
    rows = _rows(3, 1)
    rows[1] = EpisodeRow(1, "ep-1", {"a0": dict.fromkeys((k for k, _ in PANELS), math.nan)})
    image = np.asarray(Image.open(io.BytesIO(per_episode_chart(rows, approaches[:1]))))
    assert np.all(np.abs(image[..., :3].astype(int) - approaches[0][1]) <= 2, axis=2).sum() > 0


def test_episode_list_names_every_episode_and_approach() -> None:
    text = episodes_markdown(_rows(3, 2), [("a0", plan_color(0)), ("a1", plan_color(1))])
    assert "| episode | id | μ a0 | μ a1 |" in text
    assert text.count("`ep-") == 3


def test_table_rows_start_with_a_swatch_of_their_colour() -> None:
    image = np.asarray(draw_table("t", ["", "x"], [[("first", (213, 94, 0)), ("1.0", None)],
                                                   [("second", (0, 158, 115)), ("2.0", None)]]))
    for color in ((213, 94, 0), (0, 158, 115)):
        mask = np.all(image == color, axis=2)
        cols = np.flatnonzero(mask.any(axis=0))
        assert mask.sum() >= 100
        assert cols.max() < 40  # at the row's start, left of its name
