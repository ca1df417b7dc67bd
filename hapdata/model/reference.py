"""What a model is, from one declared field, without torch: :func:`resolve_model`.

Every command that takes a model (``plan --model``, ``train --init-from``, ``ensemble``,
``export onnx``, ``inspect``, ``info``, ``irl``, ``reproduce``) turns what the user typed into
a :class:`ModelRef` here first, and loads it through that reference
(:mod:`hapdata.model.loading`). What the thing is comes from one declaration each:

================================  ===================================================
what was named                    what says what it is
================================  ===================================================
a folder (a run, an ensemble)     its manifest's ``kind`` (``FOLDER/hapdata.json``,
                                  :mod:`hapdata.manifest`): ``fcn-run`` → a path
                                  prediction, ``medirl-run`` → a cost map, ``irl-run``
                                  → social-cost weights, ``ensemble`` → its
                                  ``members_kind``
``pretrained:NAME``               the shipped folder's manifest (as a folder)
a ``.h5`` / ``.hdf5`` file        the Keras HDF5 format: one of the authors' published
                                  networks, a path prediction; its encoding from the
                                  network (:mod:`hapdata.model.published`)
================================  ===================================================

The reference then checks that the rest of the folder agrees (a run's checkpoint is a path
predictor's or a cost map's as its kind says; an IRL run has finished; an ensemble's members
are of its kind and still the networks it was made of) and refuses, with one line naming the
folder or file, anything else: a folder of another kind (a plan folder, an export), a folder
without a manifest, a run that has not finished an epoch.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, get_args

from hapdata.errors import CheckpointError, ConfigError, FileError
from hapdata.manifest import KIND_WORDS, require_manifest
from hapdata.model.config import COST_HEADS
from hapdata.model.pretrained import PRETRAINED_PREFIX, is_pretrained, resolve_pretrained
from hapdata.model.record import checkpoint_paths, read_record
from hapdata.model.social import social_model_path
from hapdata.references import relative_reference, resolve_entry, sha256_file

ModelKind = Literal["path-prediction", "cost-map", "social-cost"]
"""What a model gives the planner: a predicted path grid (FCN: the cost and the sampling
density), a cost map (medirl: the cost per metre), or the weights of the social cost (IRL)."""
MODEL_KINDS: tuple[str, ...] = get_args(ModelKind)
MODEL_KIND_WORDS: dict[str, str] = {
    "path-prediction": "an FCN path prediction",
    "cost-map": "a learned cost map (medirl)",
    "social-cost": "learned social-cost weights (IRL)",
}

ModelSource = Literal["run", "pretrained", "published", "ensemble"]
"""Where a model comes from: a run folder, weights shipped with hapdata, one of the authors'
published Keras files, or an ensemble folder."""

FOLDER_MODELS: dict[str, ModelKind] = {"fcn-run": "path-prediction",
                                       "medirl-run": "cost-map", "irl-run": "social-cost"}
"""The folder kinds that are models, and the model each is."""
NETWORK_KINDS = ("path-prediction", "cost-map")
"""The model kinds that are networks (they load as predictors; an ensemble averages them)."""

ENSEMBLE_FILE = "ensemble.json"
ENSEMBLE_FORMAT = "hapdata.ensemble"
ENSEMBLE_VERSION = 2
"""2: members with their kind and their weights' SHA-256 (1, of hapdata 0.1: paths only)."""

WANTED = ("a model (a run folder of hapdata train or irl fit, an ensemble folder, a published "
          ".h5 file or pretrained:NAME)")


@dataclass(frozen=True)
class ModelRef:
    """A model, resolved: what it is and where its files are."""

    spec: str
    """What the user named (a path, or ``pretrained:NAME``)."""
    path: Path
    """Its folder (run, shipped weights, ensemble) or file (``.h5``)."""
    kind: ModelKind
    """What it gives the planner (:data:`ModelKind`)."""
    source: ModelSource
    """Where it comes from (:data:`ModelSource`)."""
    encoding: str = ""
    """A network's input encoding ('' for social-cost weights and ensembles: each member
    encodes the grid its own way)."""
    weights_sha256: str = ""
    """The SHA-256 of a network's weights file (its checkpoint's tensors, or the ``.h5``);
    '' for social-cost weights and ensembles."""
    checkpoint: str = "best"
    """A run's checkpoint that loads (``best`` or ``last``)."""
    sampling_bias: float | None = None
    """A cost map's sampling bias, the one it learned with (medirl's ``bias``; an ensemble's:
    its members' mean); None for the other kinds."""
    members: tuple[ModelRef, ...] = ()
    """An ensemble's members (each a network of the ensemble's kind)."""

    @property
    def is_network(self) -> bool:
        """Whether it runs a network (a path prediction or a cost map)."""
        return self.kind in NETWORK_KINDS

    def describe(self) -> str:
        """The model in words, one line: ``"an FCN path prediction (run runs/a)"``."""
        words = MODEL_KIND_WORDS[self.kind]
        if self.source == "ensemble":
            return f"an ensemble of {len(self.members)} x {words} ({self.spec})"
        where = {"run": "run", "pretrained": "shipped weights", "published": "published Keras "
                 "network"}[self.source]
        extra = f", encoding {self.encoding}" if self.encoding else ""
        return f"{words} ({where} {self.spec}{extra})"

    def to_dict(self, *, relative_to: str | os.PathLike[str] | None = None
                ) -> dict[str, Any]:
        """The reference as JSON (``plan.json``, ``hapdata info --json``); with
        ``relative_to``, its paths relative to that folder (a record that moves with it,
        :mod:`hapdata.references`)."""
        spec = self.spec if relative_to is None else relative_reference(self.spec, relative_to)
        out: dict[str, Any] = {"spec": spec, "kind": self.kind, "source": self.source}
        if self.encoding:
            out["encoding"] = self.encoding
        if self.weights_sha256:
            out["weights_sha256"] = self.weights_sha256
        if self.sampling_bias is not None:
            out["sampling_bias"] = self.sampling_bias
        if self.members:
            out["members"] = [m.to_dict(relative_to=relative_to) for m in self.members]
        return out


def resolve_model(spec: str | os.PathLike[str], *, checkpoint: str = "best",
                  kinds: tuple[str, ...] | None = None, encoding: str | None = None,
                  what: str = "the model") -> ModelRef:
    """The :class:`ModelRef` of ``spec`` (module docstring), torch-free.

    ``checkpoint``: the run checkpoint to load (``best``, ``last``). ``kinds``: the model
    kinds the caller can use (None: any); another kind is refused with one line naming it and
    them. ``encoding``: a published network's input encoding, where the caller knows it
    better than the network says (:mod:`hapdata.model.published`). ``what`` names the
    argument in messages (``"--init-from"``).
    """
    text = os.fspath(spec)
    if is_pretrained(text):
        ref = _folder(text, resolve_pretrained(text), checkpoint, "pretrained")
    else:
        path = Path(text)
        if path.is_dir():
            ref = _folder(text, path, checkpoint, "run")
        elif path.exists() or path.suffix.lower() in (".h5", ".hdf5"):
            ref = _published(text, path, encoding)
        else:
            raise FileError(path, f"no such file or folder ({what}: expected {WANTED})")
    if kinds is not None and ref.kind not in kinds:
        wanted = " or ".join(MODEL_KIND_WORDS[k] for k in kinds)
        raise ConfigError(f"{text}: {what} is {ref.describe()}; this needs {wanted}")
    return ref


def _published(spec: str, path: Path, encoding: str | None) -> ModelRef:
    from hapdata.model.published import PUBLISHED_SUFFIXES, read_published

    if path.suffix.lower() not in PUBLISHED_SUFFIXES:
        raise FileError(path, f"not a model: a file is a model only as a published Keras "
                              f"network ({'/'.join(PUBLISHED_SUFFIXES)}); expected {WANTED}")
    net = read_published(path, encoding=encoding)
    return ModelRef(spec, path, "path-prediction", "published", encoding=net.encoding,
                    weights_sha256=_file_digest(path))


def _file_digest(path: Path) -> str:
    try:
        return sha256_file(path)
    except OSError as exc:
        raise FileError(path, f"cannot read: {exc.strerror or exc}") from exc


def _folder(spec: str, path: Path, checkpoint: str, source: ModelSource) -> ModelRef:
    manifest = require_manifest(path, wanted=WANTED)
    if manifest.kind == "ensemble":
        if source == "pretrained":
            raise FileError(path, "shipped weights cannot be an ensemble")
        kind = manifest.fields.get("members_kind")
        if kind not in NETWORK_KINDS:
            raise FileError(path, f"an ensemble whose manifest declares members_kind "
                                  f"{kind!r}, not one of {', '.join(NETWORK_KINDS)}")
        return _ensemble(spec, path, checkpoint, kind)
    kind = FOLDER_MODELS.get(manifest.kind)
    if kind is None:
        raise FileError(path, f"is {manifest.words}, not {WANTED}")
    if kind == "social-cost":
        if not social_model_path(path).is_file():
            raise FileError(path, f"an IRL run that has not finished: no "
                                  f"{social_model_path(path).name} yet (resume it with "
                                  f"hapdata irl fit --resume)")
        return ModelRef(spec, path, kind, source)
    return _network_run(spec, path, kind, checkpoint, source=source,
                        folder_kind=manifest.kind)


def _network_run(spec: str, path: Path, kind: ModelKind, checkpoint: str, *,
                 source: ModelSource, folder_kind: str) -> ModelRef:
    if checkpoint not in ("best", "last"):
        raise ConfigError(f"checkpoint {checkpoint!r}: a run has 'best' and 'last'")
    record_path, _ = checkpoint_paths(path, checkpoint)
    if not record_path.is_file():
        raise FileError(path, f"is {KIND_WORDS[folder_kind]} that has not finished an epoch "
                              f"yet: no {record_path.name} (resume it, or wait for it)")
    record = read_record(record_path)
    model = record.get("model")
    head = model.get("head", "relu") if isinstance(model, dict) else None
    if (head in COST_HEADS) != (kind == "cost-map"):
        raise CheckpointError(record_path, f"its network's head is {head!r}, which does not "
                                           f"make {MODEL_KIND_WORDS[kind]} as the folder's "
                                           f"manifest says ({folder_kind})")
    train = record.get("train")
    train = train if isinstance(train, dict) else {}
    bias = None
    if kind == "cost-map":
        medirl = train.get("medirl")
        bias = _number(medirl.get("bias")) if isinstance(medirl, dict) else None
        bias = 0.0 if bias is None else bias
    return ModelRef(spec, path, kind, source, encoding=str(train.get("encoding", "five")),
                    weights_sha256=str(record["weights_sha256"]), checkpoint=checkpoint,
                    sampling_bias=bias)


def _number(value: object) -> float | None:
    return float(value) if isinstance(value, int | float) and not isinstance(value, bool) \
        else None


# --- ensembles -------------------------------------------------------------------------------

@dataclass(frozen=True)
class EnsembleMember:
    """One member as an ensemble records it."""

    reference: str
    """The member as named when the ensemble was made, relative to the ensemble folder
    (or ``pretrained:NAME``)."""
    kind: ModelKind
    weights_sha256: str

    def to_dict(self) -> dict[str, Any]:
        return {"model": self.reference, "kind": self.kind,
                "weights_sha256": self.weights_sha256}


def read_ensemble(folder: str | os.PathLike[str], kind: ModelKind) -> list[EnsembleMember]:
    """The members of an ensemble folder of ``kind`` (its manifest's ``members_kind``);
    :class:`FileError` naming ``ensemble.json`` when it is not a version-2 record of
    members of that kind."""
    path = Path(folder) / ENSEMBLE_FILE
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise FileError(path, "no such file: the ensemble folder lost its record") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise FileError(path, f"cannot read the ensemble: {exc}") from exc
    if not isinstance(data, dict) or data.get("format") != ENSEMBLE_FORMAT:
        raise FileError(path, f"not a {ENSEMBLE_FORMAT} record")
    if data.get("version") != ENSEMBLE_VERSION:
        raise FileError(path, f"ensemble version {data.get('version')!r}; this hapdata reads "
                              f"version {ENSEMBLE_VERSION} (an ensemble of hapdata 0.1 "
                              f"records no member hashes: make it again)")
    members = data.get("members")
    if not isinstance(members, list) or len(members) < 2:
        raise FileError(path, "not an ensemble record (two members or more)")
    out = []
    for m in members:
        if not (isinstance(m, dict) and isinstance(m.get("model"), str)
                and m.get("kind") == kind and isinstance(m.get("weights_sha256"), str)):
            raise FileError(path, f"bad member record {m!r}")
        out.append(EnsembleMember(m["model"], kind, m["weights_sha256"]))
    return out


def _ensemble(spec: str, path: Path, checkpoint: str, kind: ModelKind) -> ModelRef:
    recorded = read_ensemble(path, kind)
    members = []
    for m in recorded:
        member = resolve_model(resolve_entry(m.reference, path), checkpoint=checkpoint)
        if member.source == "ensemble":
            raise FileError(path, f"member {m.reference} is an ensemble itself")
        if member.kind != kind:
            raise FileError(path, f"member {m.reference} is now {member.describe()}, not "
                                  f"{MODEL_KIND_WORDS[kind]} as when the ensemble was made")
        if member.weights_sha256 != m.weights_sha256:
            raise FileError(path, f"member {m.reference} is not the network the ensemble was "
                                  f"made of (its weights' SHA-256 is "
                                  f"{member.weights_sha256[:12]}..., the ensemble recorded "
                                  f"{m.weights_sha256[:12]}...): make the ensemble again")
        members.append(member)
    biases = [m.sampling_bias for m in members if m.sampling_bias is not None]
    bias = sum(biases) / len(biases) if kind == "cost-map" and biases else None
    return ModelRef(spec, path, kind, "ensemble", checkpoint=checkpoint, sampling_bias=bias,
                    members=tuple(members))


__all__ = [
    "ENSEMBLE_FILE", "ENSEMBLE_FORMAT", "ENSEMBLE_VERSION", "MODEL_KINDS", "MODEL_KIND_WORDS",
    "NETWORK_KINDS", "PRETRAINED_PREFIX", "EnsembleMember", "ModelKind", "ModelRef",
    "ModelSource", "read_ensemble", "resolve_model",
]
