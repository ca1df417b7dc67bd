"""``hapdata split DIR --scheme random|kfold|list …``: write leakage-free dataset splits."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from hapdata.cli.output import emit
from hapdata.command_report import Failure


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser(
        "split", help="Write leakage-free dataset splits",
        description="Write DIR/splits/<name>.json (episode ids per part) from the index "
                    "(built first if missing). Schemes: random (--ratios, --seed), kfold (-k), "
                    "list (--list PART=FILE ..., or --recipe FILE).")
    parser.add_argument("folder", type=Path, metavar="DIR")
    parser.add_argument("--scheme", choices=("random", "kfold", "list"), default=None,
                        help="default: list with --recipe or --list, else random")
    parser.add_argument("--ratios", default="0.8,0.1,0.1",
                        help="random: comma-separated part sizes (default 0.8,0.1,0.1)")
    parser.add_argument("--parts", default=None,
                        help="random: comma-separated part names (default train,val,test or "
                             "train,test)")
    parser.add_argument("--seed", type=int, default=0, help="random, kfold: seed (default 0)")
    parser.add_argument("-k", type=int, default=5, help="kfold: number of folds (default 5)")
    parser.add_argument("--list", action="append", default=[], metavar="PART=FILE",
                        help="list: a part and a text file of episode ids or source names, "
                             "one per line; repeatable")
    parser.add_argument("--recipe", type=Path, default=None,
                        help="list: a recipe TOML of named splits (datasets/upo_real_trajs.toml)")
    parser.add_argument("--group-by", default=None, metavar="COLUMN",
                        help="keep each value of an index column (scenario) in one part")
    parser.add_argument("--allow-overlap", action="store_true",
                        help="list: accept a name listed in two parts")
    parser.add_argument("--name", default=None, help="split name (file stem under splits/)")
    parser.set_defaults(handler=run)


def _floats(text: str) -> list[float]:
    from hapdata.errors import UsageError

    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError as exc:
        raise UsageError(f"--ratios {text!r}: expected numbers like 0.8,0.1,0.1") from exc


def run(args: argparse.Namespace) -> int:
    from hapdata.dataset import index_dataset, load_index, load_recipe, write_split
    from hapdata.dataset.index import INDEX_FILE
    from hapdata.dataset.recipe import recipe_splits
    from hapdata.dataset.split import (
        ListMatch,
        Split,
        check_lists,
        leaked_groups,
        part_counts,
        read_name_list,
        split_kfold,
        split_lists,
        split_random,
    )
    from hapdata.errors import ConfigError, UsageError

    scheme = args.scheme or ("list" if args.recipe or args.list else "random")
    if scheme != "list" and (args.recipe or args.list):
        raise UsageError(f"--recipe/--list go with --scheme list, not {scheme}")
    if not (args.folder / INDEX_FILE).is_file():
        print(f"no {INDEX_FILE} in {args.folder}: indexing it first", file=sys.stderr)
        index_dataset(args.folder, progress="never")
    table = load_index(args.folder)

    made: list[tuple[Split, list[ListMatch]]] = []
    if scheme == "random":
        parts = args.parts.split(",") if args.parts else None
        made.append((split_random(table, _floats(args.ratios), seed=args.seed,
                                  group_by=args.group_by, part_names=parts,
                                  name=args.name or "random"), []))
    elif scheme == "kfold":
        made += [(s, []) for s in split_kfold(table, args.k, seed=args.seed,
                                              group_by=args.group_by, name=args.name)]
    elif args.recipe is not None:
        if args.list:
            raise UsageError("give --recipe or --list, not both")
        made += recipe_splits(table, load_recipe(args.recipe), group_by=args.group_by)
    else:
        if not args.list:
            raise UsageError("--scheme list needs --list PART=FILE (repeatable) or --recipe")
        lists: dict[str, list[str]] = {}
        for spec in args.list:
            part, sep, file = spec.partition("=")
            if not sep or not part or not file:
                raise UsageError(f"--list {spec!r}: expected PART=FILE")
            if part in lists:
                raise UsageError(f"--list {spec!r}: part {part!r} is given twice; put its "
                                 f"names in one file")
            lists[part] = read_name_list(Path(file))
        made.append(split_lists(table, lists, name=args.name or "list",
                                params={"lists": {p: f for p, _, f in
                                                  (s.partition("=") for s in args.list)}},
                                group_by=args.group_by, allow_overlap=args.allow_overlap))

    failures: list[Failure] = []
    lines: list[str] = []
    written: list[dict[str, Any]] = []
    for split, matches in made:
        try:  # a split of lists with an empty part is not written; the others are
            check_lists(split, matches)
        except ConfigError as exc:
            failures.append(Failure(split.name, str(exc)))
            print(f"hapdata split: error: {exc}", file=sys.stderr)
            continue
        path = write_split(args.folder, split)
        counts = part_counts(split, table, split.group_by)
        what = ", ".join(f"{part} {n} episodes / {g} groups" for part, (n, g) in counts.items())
        lines.append(f"{split.name}: {what} -> {path}")
        lines += [f"  {m.describe()}" for m in matches]
        written.append({"name": split.name, "path": path,
                        "parts": {part: {"episodes": n, "groups": g}
                                  for part, (n, g) in counts.items()}})
        if split.overlap:
            print(f"  warning: in more than one part (as listed): {', '.join(split.overlap)}",
                  file=sys.stderr)
        if split.scheme == "list" and split.group_by:
            leaked = leaked_groups(split, table, split.group_by)
            if leaked:
                print(f"  warning: {len(leaked)} {split.group_by} values in more than one "
                      f"part: {', '.join(leaked)}", file=sys.stderr)
    emit(args, lines, ok=not failures, failures=failures, splits=written)
    return 1 if failures else 0
