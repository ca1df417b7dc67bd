"""Atomic writes of the report's files (CSV, Markdown, JSON, PNG)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pandas as pd

from hapdata.mcapio.atomic import write_atomic


def write_bytes(path: Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (a ``FileError`` naming it on failure)."""
    return write_atomic(path, data)


def write_text(path: Path, text: str) -> Path:
    return write_bytes(path, text.encode("utf-8"))


def write_json(path: Path, data: Any) -> Path:
    """Indented JSON; NaN and infinities become ``null``."""
    return write_text(path, json.dumps(_plain(data), indent=1, sort_keys=False) + "\n")


def write_csv(path: Path, table: pd.DataFrame) -> Path:
    """CSV with a header, no index; floats to 10 significant digits, NaN as empty."""
    return write_text(path, table.to_csv(index=False, float_format="%.10g"))


def _plain(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    return value
