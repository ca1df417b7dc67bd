"""The static part of a recording: the class annotation context and the scene's axes."""

from __future__ import annotations

import rerun as rr

from hapdata.inspect.entities import WORLD, join
from hapdata.inspect.palette import CLASSES


def annotation_context() -> rr.AnnotationContext:
    """Class ids, names and colours of :data:`hapdata.inspect.palette.CLASSES`."""
    return rr.AnnotationContext([rr.ClassDescription(
        info=rr.AnnotationInfo(id=c.id, label=c.name, color=(*c.color, c.alpha)))
        for c in CLASSES])


def log_context(stream: rr.RecordingStream, *, prefix: str = "") -> None:
    """Log the annotation context at the root (``/<prefix>``) and z-up axes on ``world``.

    Static and idempotent: every logger calls it unless told not to, so a notebook user
    need not.
    """
    stream.log(join(prefix, ""), annotation_context(), static=True)
    stream.log(join(prefix, WORLD), rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
