"""Several trained networks of one kind as one model: the mean of their outputs.

An ensemble is a folder declared ``ensemble`` (``hapdata.json``, with the members' kind as
``members_kind``: path predictions, or cost maps) holding ``ensemble.json``::

    {"format": "hapdata.ensemble", "version": 2,
     "members": [{"model": "../runs/a", "kind": "path-prediction",
                  "weights_sha256": "..."}, ...]}

(members relative to the folder, or ``pretrained:<name>``, or published ``.h5`` files). Path
predictions average as path grids and plan as one (prediction cost, sampling bias); cost
maps average as cost maps and plan as one (:mod:`hapdata.plan.batch`; the mean is
:class:`hapdata.model.predictor.Ensemble`): the reference
(:mod:`hapdata.model.reference`) gives the kind, and members of two kinds are refused when
the ensemble is made. Each member's weights' SHA-256 is recorded: a member replaced by
another network after the ensemble was made is refused when it is loaded.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from hapdata import __version__
from hapdata.errors import ConfigError
from hapdata.files import write_json
from hapdata.manifest import claim_folder
from hapdata.model.reference import (
    ENSEMBLE_FILE,
    ENSEMBLE_FORMAT,
    ENSEMBLE_VERSION,
    MODEL_KIND_WORDS,
    EnsembleMember,
    ModelRef,
    resolve_model,
)
from hapdata.references import relative_reference


def _same_place(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve()
    except OSError:
        return False


def write_ensemble(members: Sequence[str | os.PathLike[str]],
                   out_dir: str | os.PathLike[str]) -> Path:
    """Write an ensemble folder of ``members`` (run folders, ``.h5`` files,
    ``pretrained:<name>``), all networks of one kind, each loaded once to check it; returns
    ``out_dir/ensemble.json``. Refused: fewer than two members, members of two kinds (a path
    prediction and a cost map cannot be averaged), social-cost weights or ensembles as
    members, an ``out_dir`` that is one of the members or a folder of another kind."""
    from hapdata.model.loading import load_predictor

    if len(members) < 2:
        raise ConfigError(f"an ensemble needs two members or more, got {len(members)}")
    refs: list[ModelRef] = [resolve_model(m, kinds=("path-prediction", "cost-map"),
                                          what="an ensemble member") for m in members]
    out = Path(out_dir)
    for ref in refs:
        if ref.source == "ensemble":
            raise ConfigError(f"{ref.spec}: an ensemble cannot be a member of another; name "
                              f"its members")
        if ref.source != "published" and _same_place(ref.path, out):
            raise ConfigError(f"-o {out}: is the member {ref.spec}; an ensemble is written "
                              f"into a folder of its own")
    kinds = {r.kind for r in refs}
    if len(kinds) > 1:
        raise ConfigError("an ensemble's members are of one kind: "
                          + "; ".join(f"{r.spec} is {MODEL_KIND_WORDS[r.kind]}" for r in refs))
    for ref in refs:
        load_predictor(ref)  # a member that does not load is refused now, not at planning
    kind = refs[0].kind
    claim_folder(out, "ensemble", fields={"members_kind": kind}, command="hapdata ensemble")
    record = {"format": ENSEMBLE_FORMAT, "version": ENSEMBLE_VERSION,
              "hapdata_version": __version__,
              "members": [EnsembleMember(relative_reference(m, out), r.kind,
                                         r.weights_sha256).to_dict()
                          for m, r in zip(members, refs, strict=True)]}
    target = out / ENSEMBLE_FILE
    write_json(target, record, what="the ensemble")
    return target
