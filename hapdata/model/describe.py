"""What ``hapdata info MODEL`` says of a model, without torch: :func:`describe_model`.

For any model a command takes (a run folder, an ensemble, ``pretrained:NAME``, a published
``.h5``): its kind and source (:mod:`hapdata.model.reference`), the network (architecture,
head, parameters, input encoding), what it was trained on (a run's split and dataset, a
shipped model's card, a published model's authors), its scores (the best epoch's
validation scores, the test scores of the run's evaluations, the authors' own test MSE of a
published file), its licence (shipped and published weights), an ensemble's members, an IRL
run's learned weights. Everything is read from the files' records; nothing is loaded.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

from hapdata.model.architecture import Conv, msfcn8_layers
from hapdata.model.config import ModelConfig
from hapdata.model.pretrained import MODEL_CARD
from hapdata.model.record import checkpoint_paths, read_record
from hapdata.model.reference import MODEL_KIND_WORDS, ModelRef, resolve_model

AUTHORS_LICENCE = ("BSD-3-Clause (the authors' published networks, robotics-upo/"
                   "upo_fcn_learning)")


def parameter_count(config: ModelConfig) -> int:
    """The network's trainable parameters for ``config`` (weights and biases of its convs)."""
    return sum(c.kernel * c.kernel * c.in_channels * c.out_channels + c.out_channels
               for c in msfcn8_layers(config) if isinstance(c, Conv))


def _json(path: Path) -> dict[str, Any] | None:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


ARCHITECTURE_NAMES = {"msfcn8": "MSFCN8", "ladder": "MSFCN8 ladder"}
"""How ``info`` names each architecture
(:attr:`~hapdata.model.config.ModelConfig.architecture`)."""


def _network(config: ModelConfig) -> dict[str, Any]:
    return {**config.to_dict(), "architecture": ARCHITECTURE_NAMES[config.architecture],
            "parameters": parameter_count(config)}


def _card(path: Path) -> dict[str, str]:
    """A shipped model card's title line, its data and licence sections (first paragraph)."""
    try:
        text = (path / MODEL_CARD).read_text(encoding="utf-8")
    except OSError:
        return {}
    out: dict[str, str] = {}
    for key, heading in (("trained_on", "Data"), ("licence", "Licence")):
        match = re.search(rf"^## {heading}\n+(.+?)(?:\n\n|\Z)", text, re.M | re.S)
        if match:
            text_ = " ".join(match.group(1).split())
            # (the first sentence: the card says the rest)
            out[key] = re.split(r"(?<=[.)])\s+(?=[A-Z(])", text_, maxsplit=1)[0]
    return out


def _run(ref: ModelRef) -> dict[str, Any]:
    record_path, _ = checkpoint_paths(ref.path, ref.checkpoint)
    record = read_record(record_path)
    model = ModelConfig.from_dict(record["model"])
    raw = record.get("train")
    train: dict[str, Any] = raw if isinstance(raw, dict) else {}
    nested = train.get("data")
    data: dict[str, Any] = nested if isinstance(nested, dict) else train
    out: dict[str, Any] = {"network": _network(model), "epoch": int(record["epoch"]),
                           "checkpoint": ref.checkpoint,
                           "validation": {k: v for k, v in dict(record.get("metrics") or {}
                                                                 ).items()
                                          if k.startswith("val_")}}
    trained = {k: data[k] for k in ("dataset_dir", "split") if k in data}
    if trained:
        out["trained_on"] = trained
    tests = {}
    for path in sorted(Path(ref.path).glob("eval-*.json")):
        scores = _json(path)
        if scores is not None and isinstance(scores.get("scores"), dict):
            tests[path.stem[len("eval-"):]] = scores["scores"]
    if tests:
        out["evaluations"] = tests
    if ref.source == "pretrained":
        out.update(_card(ref.path))
    return out


def _published(ref: ModelRef) -> dict[str, Any]:
    from hapdata.model.published import read_published

    net = read_published(ref.path, encoding=ref.encoding)
    out: dict[str, Any] = {"network": _network(net.model_config),
                           "weights_digest": net.digest, "licence": AUTHORS_LICENCE}
    if net.known is not None:
        out.update(published_as=net.known.name, trained_on=net.known.trained_on,
                   authors_test_mse=net.known.authors_test_mse)
    else:
        out["licence"] = "unknown (not one of the authors' four files)"
    return out


def _social(ref: ModelRef) -> dict[str, Any]:
    from hapdata.model.social import load_social_model

    model = load_social_model(ref.path)
    out: dict[str, Any] = {"weights": model.weights.to_dict()}
    source = model.source
    if source:
        out["learner"] = source.get("method")
        out["updates"] = source.get("updates")
        config = source.get("config")
        if isinstance(config, dict):
            out["trained_on"] = {k: config[k] for k in ("dataset_dir", "split") if k in config}
    return out


def describe_model(spec: str) -> dict[str, Any]:
    """What ``spec`` is, as plain data (the module docstring); the reference's error naming
    the folder or file when it is not a model."""
    ref = resolve_model(spec)
    out: dict[str, Any] = {"model": spec, "kind": ref.kind,
                           "kind_words": MODEL_KIND_WORDS[ref.kind], "source": ref.source,
                           "path": str(ref.path), "description": ref.describe()}
    if ref.encoding:
        out["encoding"] = ref.encoding
    if ref.sampling_bias is not None:
        out["sampling_bias"] = ref.sampling_bias
    if ref.weights_sha256:
        out["weights_sha256"] = ref.weights_sha256
    if ref.source == "ensemble":
        out["members"] = [describe_model(str(m.path) if m.source != "pretrained" else m.spec)
                          for m in ref.members]
    elif ref.source == "published":
        out.update(_published(ref))
    elif ref.kind == "social-cost":
        out.update(_social(ref))
    else:
        out.update(_run(ref))
    return out


def format_model(info: dict[str, Any], indent: str = "") -> str:
    """:func:`describe_model`'s record as text, one fact a line."""
    lines = [f"{indent}{info['model']}: {info['description']}"]
    net = info.get("network")
    if net:
        lines.append(f"{indent}  network: {net['architecture']} ({net['parameters']:,} "
                     f"parameters), head {net['head']}, {net['in_channels']} input channel(s), "
                     f"widths {net['coarse_width']}/{net['fine_width']}, dropout "
                     f"{net['dropout']}, pool origin {net['pool_origin']}")
    for key, words in (("sampling_bias", "sampling bias"),):
        if key in info:
            lines.append(f"{indent}  {words}: {info[key]}")
    if "epoch" in info:
        lines.append(f"{indent}  weights: checkpoint {info['checkpoint']}, {info['epoch']} "
                     f"epoch(s) trained")
    trained = info.get("trained_on")
    if isinstance(trained, dict):
        lines.append(f"{indent}  trained on: " + ", ".join(f"{k} {v}"
                                                          for k, v in trained.items()))
    elif trained:
        lines.append(f"{indent}  trained on: {trained}")
    if info.get("validation"):
        lines.append(f"{indent}  validation (best epoch): " + ", ".join(
            f"{k[len('val_'):]} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
            for k, v in info["validation"].items()))
    for name, scores in dict(info.get("evaluations") or {}).items():
        lines.append(f"{indent}  scores {name}: " + ", ".join(
            f"{k} {v:.4g}" for k, v in scores.items() if isinstance(v, int | float)))
    if "authors_test_mse" in info:
        lines.append(f"{indent}  the authors' test MSE: {info['authors_test_mse']} "
                     f"({info['published_as']})")
    if "weights" in info:
        lines.append(f"{indent}  learned weights ({info.get('learner')}, "
                     f"{info.get('updates')} updates): " + ", ".join(
                         f"{k} {v:.3f}" for k, v in info["weights"].items()))
    if "licence" in info:
        lines.append(f"{indent}  licence: {info['licence']}")
    if "weights_sha256" in info:
        lines.append(f"{indent}  weights SHA-256: {info['weights_sha256']}")
    lines.extend(format_model(member, indent + "  ") for member in info.get("members", ()))
    return "\n".join(lines)
