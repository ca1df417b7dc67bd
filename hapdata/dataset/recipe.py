"""Split recipes: named splits given by lists of names, in a TOML file.

A recipe (``datasets/upo_real_trajs.toml``) defines one or more splits, each a table of part
name to a list of episode ids or source names::

    name = "upo_real_trajs"
    description = "..."
    [splits.set1]
    train = ["sc1-2017-08-11_10:32:23.bag", ...]
    test = ["sc1-2017-08-16_12:32:01.bag", ...]

``hapdata split DIR --recipe FILE`` writes one split file per recipe split, with the names
found in the dataset, and reports how many of the listed names are present.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from hapdata.dataset.split import ListMatch, Split, check_name, split_lists
from hapdata.errors import ConfigError
from hapdata.files import read_text


@dataclass(frozen=True)
class Recipe:
    """Named splits by lists of names."""

    name: str
    """Name of the dataset the recipe is for."""
    splits: dict[str, dict[str, tuple[str, ...]]]
    """Split name to part name to listed names (in the recipe's order)."""
    description: str = ""
    """What the splits are (and where they come from)."""
    allow_overlap: bool = False
    """The lists put some names in two parts of a split, and the recipe says so on purpose."""


def load_recipe(path: str | Path) -> Recipe:
    """Read and check a recipe TOML file."""
    p = Path(path)
    try:
        data = tomllib.loads(read_text(p, what="the recipe"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{p}: not valid TOML: {exc}") from exc
    known = {"name", "description", "splits", "allow_overlap"}
    if unknown := sorted(set(data) - known):
        raise ConfigError(f"{p}: unknown key {unknown[0]!r} (known: {', '.join(sorted(known))})")
    allow = data.get("allow_overlap", False)
    if not isinstance(allow, bool):
        raise ConfigError(f"{p}: 'allow_overlap' must be true or false")
    splits = data.get("splits")
    if not isinstance(splits, dict) or not splits:
        raise ConfigError(f"{p}: no [splits.<name>] tables")
    out: dict[str, dict[str, tuple[str, ...]]] = {}
    for sname, parts in splits.items():
        try:
            check_name(sname)
        except ConfigError as exc:
            raise ConfigError(f"{p}: [splits.{sname}]: {exc}") from exc
        if not isinstance(parts, dict) or not parts:
            raise ConfigError(f"{p}: [splits.{sname}] must map part names to lists of names")
        out[sname] = {}
        for part, names in parts.items():
            if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
                raise ConfigError(f"{p}: [splits.{sname}] {part!r} must be a list of strings")
            out[sname][part] = tuple(names)
    return Recipe(str(data.get("name", p.stem)), out, str(data.get("description", "")), allow)


def recipe_splits(table: pd.DataFrame, recipe: Recipe, *, group_by: str | None = None,
                  ) -> list[tuple[Split, list[ListMatch]]]:
    """The recipe's splits over the episodes of ``table``, with what was found of each list."""
    return [split_lists(table, parts, name=sname, group_by=group_by,
                        params={"recipe": recipe.name}, allow_overlap=recipe.allow_overlap)
            for sname, parts in recipe.splits.items()]
