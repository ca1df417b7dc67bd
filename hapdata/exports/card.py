"""Dataset cards: the ``README.md`` with YAML front matter that the Hugging Face Hub and
``datasets.load_dataset`` read (``configs``/``data_files``, ``dataset_info``, ``license``).

The YAML is written here, without a YAML library: block mappings and lists, plain scalars
only where they cannot be misread (words of letters, digits and ``_ . / * -``), anything
else as a JSON string, which is a valid YAML double-quoted scalar.
"""

from __future__ import annotations

import json
import math
import re
import shlex
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from hapdata import __version__

_PLAIN = re.compile(r"^[A-Za-z_][A-Za-z0-9_./*-]*$")
# YAML 1.1 reads these words as booleans or null when unquoted.
_RESERVED = {"y", "n", "yes", "no", "on", "off", "true", "false", "null", "none", "~"}

HF_LICENCES = {
    "apache-2.0": "apache-2.0", "mit": "mit", "bsd-3-clause": "bsd-3-clause",
    "bsd-2-clause": "bsd-2-clause", "bsd": "bsd", "cc0": "cc0-1.0", "cc0-1.0": "cc0-1.0",
    "cc-by-4.0": "cc-by-4.0", "cc-by-sa-4.0": "cc-by-sa-4.0", "cc-by-nc-4.0": "cc-by-nc-4.0",
    "cc-by-nc-sa-4.0": "cc-by-nc-sa-4.0", "gpl-3.0": "gpl-3.0", "lgpl-3.0": "lgpl-3.0",
    "odc-by": "odc-by", "pddl": "pddl",
}
"""SPDX-style names (lower case) to the Hub's licence identifiers."""

PAPER_BIBTEX = """@inproceedings{perez2018learning,
  title     = {Learning Human-Aware Path Planning with Fully Convolutional Networks},
  author    = {P{\\'e}rez-Higueras, Noé and Caballero, Fernando and Merino, Luis},
  booktitle = {IEEE International Conference on Robotics and Automation (ICRA)},
  year      = {2018}
}"""


def _scalar(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else "null"
    text = str(value)
    if _PLAIN.match(text) and text.lower() not in _RESERVED:
        return text
    return json.dumps(text, ensure_ascii=False)


def _lines(value: Any, indent: int) -> list[str]:
    pad = " " * indent
    if isinstance(value, Mapping):
        if not value:
            return [pad + "{}"]
        out: list[str] = []
        for k, v in value.items():
            key = _scalar(str(k))
            if isinstance(v, Mapping | list | tuple) and v:
                out.append(f"{pad}{key}:")
                out += _lines(v, indent + (0 if isinstance(v, list | tuple) else 2))
            else:
                out.append(f"{pad}{key}: {_inline(v)}")
        return out
    if isinstance(value, list | tuple):
        if not value:
            return [pad + "[]"]
        out = []
        for item in value:
            if isinstance(item, Mapping | list | tuple) and item:
                inner = _lines(item, indent + 2)
                out.append(f"{pad}- {inner[0].lstrip()}")
                out += inner[1:]
            else:
                out.append(f"{pad}- {_inline(item)}")
        return out
    return [pad + _scalar(value)]


def _inline(value: Any) -> str:
    if isinstance(value, Mapping):
        return "{}"
    if isinstance(value, list | tuple):
        return "[]"
    return _scalar(value)


def yaml_text(value: Mapping[str, Any]) -> str:
    """A mapping as block YAML (see the module docstring), ending in a newline."""
    return "\n".join(_lines(value, 0)) + "\n"


def card_text(front_matter: Mapping[str, Any], body: str) -> str:
    """A dataset card: ``---``, the YAML front matter, ``---``, then the Markdown body."""
    return f"---\n{yaml_text(front_matter)}---\n\n{body.strip()}\n"


def hub_licence(licences: Iterable[str]) -> str:
    """The Hub's licence identifier for the episodes' licences: the one identifier they all
    share (``"BSD-3-Clause (Service Robotics Lab...)"`` gives ``bsd-3-clause``), ``other``
    when they differ or are not one the Hub knows, ``unknown`` when none is given."""
    ids = set()
    for text in licences:
        words = text.strip().split()
        if not words:
            ids.add("unknown")
            continue
        ids.add(HF_LICENCES.get(words[0].lower(), "other"))
    if not ids:
        return "unknown"
    return ids.pop() if len(ids) == 1 else "other"


def size_category(n: int) -> str:
    """The Hub's ``size_categories`` value for ``n`` examples."""
    for limit, name in ((1_000, "n<1K"), (10_000, "1K<n<10K"), (100_000, "10K<n<100K"),
                        (1_000_000, "100K<n<1M"), (10_000_000, "1M<n<10M")):
        if n < limit:
            return name
    return "10M<n<100M"


def markdown_table(header: Iterable[str], rows: Iterable[Iterable[Any]]) -> str:
    """A Markdown table (cells with ``|`` escaped)."""
    def cell(v: Any) -> str:
        return str(v).replace("|", "\\|").replace("\n", " ")
    head = list(header)
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in rows]
    return "\n".join(lines)


def licence_lines(licences: Mapping[str, int]) -> str:
    """The episodes' licences and how many episodes each covers, as Markdown list items."""
    if not licences:
        return "- not stated in the episodes' metadata"
    return "\n".join(f"- {text or '(not stated)'}: {n} episode{'s' * (n != 1)}"
                     for text, n in sorted(licences.items()))


def made_with(command: str) -> str:
    """The 'how it was made' line of a card."""
    return f"Written by hapdata {__version__} with `{command}`."


def export_command(kind: str, root: Path, out: Path, *, split: str | None = None,
                   extra: tuple[str, ...] = ()) -> str:
    """The ``hapdata export KIND`` command line of an export, with the folders' names only
    (a card travels with the dataset; absolute paths would not mean anything elsewhere)."""
    args = ["hapdata", "export", kind, root.name or str(root), "-o", out.name or str(out)]
    if split is not None:
        args += ["--split", split]
    return shlex.join([*args, *extra])
