"""A training run directory into a Rerun recording: :func:`log_run`.

Read from the run directory (the layout of ``docs/training.md``): ``metrics.csv`` becomes
one scalar series per column on the ``epoch`` timeline (``train_X`` / ``val_X`` as
``runs/<run>/X/train`` and ``.../X/val``; ``lr`` and ``seconds`` as they are), and the loss
and the MSE per epoch are also drawn as charts (``runs/<run>/charts/{loss,mse}``, static
images): a recording with episodes opens on their ``time`` timeline, where a time-series
view of epochs is empty. ``config.json``, ``best.json`` and ``eval-*.json`` make a Markdown
summary. Sample predictions: the run's best checkpoint (``hapdata.train.load_model``) on
the first episodes (by id) of its split's test part (else its validation part), each drawn
in metres as its input grid, the predicted grid (scaled to its maximum, with its legend, as
a result's) and the demonstrated path. torch is imported only for the samples.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr

from hapdata.errors import FileError, HapdataError
from hapdata.inspect import entities as ent
from hapdata.inspect.chart import Series, line_chart
from hapdata.inspect.context import log_context
from hapdata.inspect.episode import PATH_RADIUS_UI, log_scene
from hapdata.inspect.geometry import Z_MARKS, Z_PREDICTION, grid_map, xyz
from hapdata.inspect.palette import (
    CLASS_ID,
    COLOR,
    CURVE_COLORS,
    class_ids,
    class_rgba,
    prediction_rgba,
    prediction_scale,
)
from hapdata.inspect.placement import Logged, Placement, Sender
from hapdata.inspect.result import prediction_legend
from hapdata.manifest import read_manifest
from hapdata.train import TrainConfig, load_config

CHARTS: tuple[tuple[str, str], ...] = (("loss", "loss"), ("mse", "MSE"))
"""The per-epoch charts: metric (``train_X``/``val_X`` columns) and its axis label."""
MEDIRL_CHARTS: tuple[tuple[str, str], ...] = (
    ("mu_m", "validation μ to the demonstration (m)"), ("mse", "visitation MSE"))
"""A medirl run's charts (its validation loss is μ, its training loss a surrogate whose level
means nothing; its MSE compares the plans' visitation with the demonstration's)."""
MU_CHART = ("mu_m", "validation μ to the demonstration (m)")
"""The extra chart of a run that selects its checkpoint by μ (``hapdata train --select-by
mu``): its validation plans' μ per epoch."""
MEDIRL_COLUMNS = {"train_loss": "train_surrogate", "val_loss": "val_mu_m"}
"""A medirl ``history.csv``'s columns under the names that say what they hold."""
CHART_SIZE = (560, 300)
METRICS_FILE = "metrics.csv"
HISTORY_FILE = "history.csv"
"""A medirl run's per-epoch table in place of ``metrics.csv`` (hapdata.train.history)."""
CONFIG_FILE = "config.json"
BEST_FILE = "best.json"


def is_run_dir(path: Path) -> bool:
    """Whether ``path`` is a training run folder: its manifest says so (an FCN or a medirl
    run, :mod:`hapdata.manifest`)."""
    try:
        manifest = read_manifest(path) if path.is_dir() else None
    except FileError:
        return False
    return manifest is not None and manifest.kind in ("fcn-run", "medirl-run")


def is_medirl_run(path: Path) -> bool:
    """Whether ``path`` is a medirl run (its manifest's kind; its table is ``history.csv``)."""
    manifest = read_manifest(path)
    return manifest is not None and manifest.kind == "medirl-run"


@dataclass(frozen=True)
class RunCurves:
    """The per-epoch columns of ``metrics.csv`` (or of a medirl run's ``history.csv``)."""

    epochs: np.ndarray
    columns: dict[str, np.ndarray] = field(default_factory=dict)
    """Column name -> values, one per epoch (NaN where the table says ``nan``)."""
    medirl: bool = False
    """A cost-map run (``hapdata train --objective medirl``): its columns renamed by
    :data:`MEDIRL_COLUMNS`, its charts :data:`MEDIRL_CHARTS`."""

    @property
    def charts(self) -> tuple[tuple[str, str], ...]:
        if self.medirl:
            return MEDIRL_CHARTS
        charts = ((("loss", "loss (MSE)"),) if self.loss_is_mse else CHARTS)
        return (*charts, MU_CHART) if "val_mu_m" in self.columns else charts

    @property
    def loss_is_mse(self) -> bool:
        """Whether the loss columns are the MSE columns (a run trained on the MSE): then one
        chart says both."""
        pairs = [(self.columns.get(f"{p}_loss"), self.columns.get(f"{p}_mse"))
                 for p in ("train", "val")]
        return all(a is not None and b is not None and a.shape == b.shape
                   and bool(np.allclose(a, b, equal_nan=True)) for a, b in pairs)


def read_curves(run_dir: Path) -> RunCurves:
    """The per-epoch table of a run (``FileError`` naming the file if unreadable)."""
    medirl = is_medirl_run(run_dir)
    path = run_dir / (HISTORY_FILE if medirl else METRICS_FILE)
    try:
        with path.open(encoding="utf-8", newline="") as f:
            reader = csv.DictReader(f)
            names = list(reader.fieldnames or [])
            rows = [{k: float(v) for k, v in row.items()} for row in reader]
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise FileError(path, f"cannot read the metrics table: {exc}") from exc
    except (ValueError, TypeError) as exc:
        raise FileError(path, f"not a numeric metrics table: {exc}") from exc
    if "epoch" not in names:
        raise FileError(path, f"not a hapdata metrics table (no 'epoch' column: {names})")
    epochs = np.array([r["epoch"] for r in rows], np.int64)
    cols = {MEDIRL_COLUMNS.get(n, n) if medirl else n: np.array([r[n] for r in rows], np.float64)
            for n in names if n != "epoch"}
    return RunCurves(epochs, cols, medirl)


def _read_json(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return {}
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise FileError(path, f"cannot read: {exc}") from exc
    return data if isinstance(data, dict) else {}


def curve_entity(column: str) -> str:
    """``train_loss`` -> ``loss/train``, ``val_mse`` -> ``mse/val``, ``lr`` -> ``lr``."""
    for part in ("train", "val"):
        if column.startswith(f"{part}_"):
            return f"{ent.path_part(column[len(part) + 1:])}/{part}"
    return ent.path_part(column)


def run_config(run_dir: Path) -> TrainConfig | None:
    """The run's configuration (None when it has none yet)."""
    if not (run_dir / CONFIG_FILE).is_file():
        return None
    return load_config(run_dir)


def sample_files(run_dir: Path, count: int) -> list[tuple[str, Path]]:
    """``(episode id, file)`` of up to ``count`` episodes to show predictions for.

    The first ids (sorted) of the run's test part, else its validation part; found through
    the dataset's split and index. Raises a :class:`HapdataError` saying what is missing.
    """
    if count <= 0:
        return []
    config = run_config(run_dir)
    if config is None:
        raise FileError(run_dir / CONFIG_FILE, "no run config: the run has not started")
    data = config.data
    dataset = Path(data.dataset_dir)  # (load_config resolved it against the run folder)
    split = data.split
    if not split or not dataset.is_dir():
        raise FileError(run_dir / CONFIG_FILE, f"the run's dataset folder {str(dataset)!r} "
                                               "is not there")
    from hapdata.dataset import load_index, load_split  # pandas and torch: only now
    from hapdata.dataset.parts import resolve_parts
    parts = resolve_parts(load_split(dataset, split), train_part=data.train_part,
                          val_part=data.val_part, test_part=data.test_part,
                          val_fraction=data.val_fraction)
    ids = sorted(parts.test or parts.val)[:count]
    table = load_index(dataset)
    files = dict(zip(table["episode_id"].astype(str), table["file"].astype(str), strict=True))
    return [(i, dataset / files[i]) for i in ids if i in files]


def _summary(run_dir: Path, curves: RunCurves, samples: list[str], note: str) -> str:
    config = run_config(run_dir)
    best = _read_json(run_dir / BEST_FILE)
    rows = [("run", f"`{run_dir}`"), ("epochs", str(len(curves.epochs)))]
    if config is not None:
        shown = {"dataset_dir": config.data.dataset_dir, "split": config.data.split,
                 "encoding": config.encoding, "loss": config.optim.loss, "lr": config.optim.lr,
                 "batch_size": config.optim.batch_size, "seed": config.optim.seed}
        rows.extend((key, f"{value}") for key, value in shown.items()
                    if not (curves.medirl and key == "loss"))
    if "epoch" in best:
        rows.append(("best epoch", str(best["epoch"])))
    if curves.medirl:
        rows.append(("objective", "medirl (the samples show cost maps)"))
    elif "val_mu_smooth_m" in curves.columns:
        rows.append(("best epoch by", "validation μ of plans on the predictions, the mean of "
                                      "the last epochs"))
    elif "val_mu_m" in curves.columns:
        rows.append(("best epoch by", "validation μ of plans on the predictions"))
    mu_val = curves.columns.get("val_mu_m")
    if mu_val is not None and np.isfinite(mu_val).any():
        rows.append(("best val μ", f"{np.nanmin(mu_val):.3f} m"))
    smooth = curves.columns.get("val_mu_smooth_m")
    if smooth is not None and np.isfinite(smooth).any():
        rows.append(("best smoothed val μ", f"{np.nanmin(smooth):.3f} m"))
    val = curves.columns.get("val_mse")
    if val is not None and np.isfinite(val).any() and not curves.medirl:
        rows.append(("best val MSE", f"{np.nanmin(val):.5f}"))
    for path in sorted(run_dir.glob("eval-*.json")):
        scores = _read_json(path).get("scores", {})
        # NaN scores are written as null (hapdata.files' JSON policy): nothing to show.
        if isinstance(scores, dict) and isinstance(scores.get("mse"), int | float):
            rows.append((path.stem, f"MSE {float(scores['mse']):.5f}"))
    if samples:
        rows.append(("samples", ", ".join(f"`{s}`" for s in samples)))
    if note:
        rows.append(("note", note))
    body = "\n".join(f"| {k} | {v} |" for k, v in rows)
    return f"### Training run `{run_dir.name}`\n\n| | |\n|---|---|\n{body}\n"


def curve_charts(curves: RunCurves, run: str) -> dict[str, bytes]:
    """PNG charts of the run's :attr:`~RunCurves.charts` (train and validation per epoch),
    by metric."""
    out = {}
    for metric, label in curves.charts:
        series = [Series("validation" if part == "val" else part, curves.epochs,
                         curves.columns[f"{part}_{metric}"], CURVE_COLORS[part])
                  for part in ("train", "val") if f"{part}_{metric}" in curves.columns]
        values = np.concatenate([np.asarray(s.y, np.float64) for s in series]) if series \
            else np.zeros(0)
        good = values[np.isfinite(values) & (values > 0)]
        log_y = bool(good.size) and float(good.max() / good.min()) > 20.0
        text = label.replace("μ", "mu")  # (PIL's built-in font has no Greek letters)
        out[metric] = line_chart(series, title=f"{run}: {text} per epoch", x_label="epoch",
                                 y_label=text + (" (log scale)" if log_y else ""),
                                 size=CHART_SIZE, log_y=log_y)
    return out


def _log_samples(send: Sender, prefix: str, run: str, run_dir: Path,
                 files: list[tuple[str, Path]], *, cost_map: bool = False) -> list[str]:
    from hapdata.mcapio import read_episode
    from hapdata.model.loading import load_model

    model = load_model(run_dir)
    shown = []
    for k, (episode_id, path) in enumerate(files):
        episode = read_episode(path, frames=False)
        pred = model.predict(episode.input_grid, episode.grid)
        base = f"samples/{k}"
        label = (episode.label_grid > 127).astype(np.float32)
        mse = float(np.mean((pred.values - label) ** 2))
        ids = class_ids(episode.input_grid, episode.style)
        send.static(ent.run_entity(prefix, run, f"{base}/input"),
                    grid_map(class_rgba(ids), episode.grid))
        scale = prediction_scale(pred.values)
        send.static(ent.run_entity(prefix, run, f"{base}/prediction"),
                    grid_map(prediction_rgba(pred.values, scale), pred.grid, z=Z_PREDICTION))
        send.static(ent.run_entity(prefix, run, f"{base}/prediction/legend"),
                    prediction_legend(scale, float(np.nanmax(pred.values)), pred.grid))
        if episode.scene is not None:
            log_scene(send, ent.run_entity(prefix, run, f"{base}/scene"), None,
                      episode.scene, episode.style, grid=episode.grid)  # (the window only)
        if episode.path is not None:
            send.static(ent.run_entity(prefix, run, f"{base}/path"), rr.LineStrips3D(
                [xyz(episode.path.xy_m, Z_MARKS)], radii=PATH_RADIUS_UI,
                class_ids=CLASS_ID["path"], colors=[COLOR["path"]], show_labels=False))
        if cost_map:  # (a cost per metre, not a path grid: an MSE to the label means nothing)
            low, high = float(np.min(pred.values)), float(np.max(pred.values))
            on_path = float(pred.values[label > 0].mean()) if label.any() else math.nan
            info = (f"`{episode_id}`: cost map {low:.2f}-{high:.2f} per metre, "
                    f"{on_path:.2f} on the demonstration")
            shown.append(f"{episode_id} (cost {on_path:.2f} on the path)")
        else:
            info = f"`{episode_id}`: MSE {mse:.5f}"
            shown.append(f"{episode_id} (MSE {mse:.4f})")
        send.static(ent.run_entity(prefix, run, f"{base}/info"),
                    rr.TextDocument(info, media_type="text/markdown"))
    return shown


def log_run(run_dir: str | Path, stream: rr.RecordingStream, *, prefix: str = "",
            samples: int = 3, name: str | None = None, context: bool = True) -> Logged:
    """Log a training run directory to ``stream`` under ``runs/<name>/`` (default: the
    folder's name): per-epoch curves, a summary and ``samples`` sample predictions.

    The curves are required (``FileError`` naming ``metrics.csv``); samples that cannot be
    made (dataset moved, no checkpoint) are skipped and the summary says why (also in
    :attr:`~hapdata.inspect.placement.Logged.counts` ``samples``).
    """
    root = Path(run_dir)
    run = ent.path_part(name if name is not None else root.resolve().name)
    send = Sender(stream)
    if context:
        log_context(stream, prefix=prefix)
    curves = read_curves(root)
    epochs = [rr.TimeColumn(ent.EPOCH_TIMELINE, sequence=curves.epochs)]
    for column, values in curves.columns.items():
        entity = ent.run_entity(prefix, run, curve_entity(column))
        part = column.split("_", 1)[0]
        send.static(entity, rr.SeriesLines(names=f"{run}: {column}",
                                           colors=CURVE_COLORS.get(part, COLOR["tree"])))
        send.columns(entity, epochs, rr.Scalars.columns(scalars=values))
    for metric, chart in curve_charts(curves, run).items():
        send.static(ent.run_entity(prefix, run, f"charts/{metric}"),
                    rr.EncodedImage(contents=chart, media_type="image/png"))
    note = ""
    titles: list[str] = []
    try:
        titles = _log_samples(send, prefix, run, root, sample_files(root, samples),
                              cost_map=curves.medirl)
    except HapdataError as exc:
        note = f"no sample predictions: {exc}"
    except (KeyError, ValueError) as exc:  # an index or split that does not fit the run
        note = f"no sample predictions: {exc!r}"
    send.static(ent.run_entity(prefix, run, "summary"), rr.TextDocument(
        _summary(root, curves, titles, note), media_type="text/markdown"))
    counts = {"epochs": len(curves.epochs), "samples": len(titles),
              "curves": len(curves.columns)}
    if note:
        counts["sample_errors"] = 1
    return Logged(frozenset(send.entities), Placement(), counts, titles=tuple(titles),
                  charts=curves.charts)
