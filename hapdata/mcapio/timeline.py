"""When each message lies on a file's timeline: the MCAP ``log_time`` of frames and curves.

Header stamps are the data (the source's stamps, as they are); ``log_time`` is what a
viewer's time slider steps through. They differ in two places (``docs/episode-format.md``):

- **Frames that share a stamp.** The authors' bags stamp at 0.1 s resolution and repeat a
  stamp on about 45 % of the frames (73 of the 162 of ``sc1-2017-08-11_10:36:59``), so frames
  logged at their stamps pile up on one instant that no time slider can step through.
  :func:`frame_log_times` spreads the ``k`` frames of one stamp evenly over the interval to
  the next stamp: strictly increasing, each at or after its own stamp and before the next
  frame's stamp, so the order and the timeline's span stay the source's.
- **The planner's cost curve**, one message per improvement at the result's stamp plus the
  planning time of the improvement (:func:`curve_log_time`), so a plot panel draws it as a
  series over the plan's second of the episode's timeline.
"""

from __future__ import annotations

import itertools
import math
import statistics
from collections.abc import Sequence


def frame_log_times(stamps_ns: Sequence[int]) -> list[int]:
    """Strictly increasing log times for frames stamped ``stamps_ns`` (in frame order).

    A run of ``k`` consecutive frames with one stamp ``s`` followed by a later stamp ``s2``
    is logged at ``s + floor(m * (s2 - s) / k)``, ``m = 0 .. k-1``; the last run of the
    episode spreads over the median interval between its distinct stamps (1 ns a frame when
    there is none). A frame whose stamp goes back in time, or a run too short to hold its
    frames 1 ns apart, is logged 1 ns after the previous frame. Frames with distinct,
    increasing stamps are logged at their stamps.
    """
    stamps = [int(s) for s in stamps_ns]
    n = len(stamps)
    steps = [b - a for a, b in itertools.pairwise(stamps) if b > a]
    typical = int(statistics.median(steps)) if steps else 0
    out: list[int] = []
    i = 0
    while i < n:
        j = i + 1
        while j < n and stamps[j] == stamps[i]:
            j += 1
        k = j - i
        if j < n and stamps[j] > stamps[i]:
            gap = stamps[j] - stamps[i]
        else:
            gap = typical if typical >= k else k
        out.extend(stamps[i] + (m * gap) // k for m in range(k))
        i = j
    for t in range(1, n):
        if out[t] <= out[t - 1]:
            out[t] = out[t - 1] + 1
    return out


def curve_log_time(stamp_ns: int, time_s: float) -> int:
    """The log time of a cost-curve point ``time_s`` seconds into a plan stamped
    ``stamp_ns`` (rounded to the nanosecond; a non-finite or negative time is at the
    stamp)."""
    if not math.isfinite(time_s) or time_s <= 0:
        return stamp_ns
    return stamp_ns + round(time_s * 1e9)
