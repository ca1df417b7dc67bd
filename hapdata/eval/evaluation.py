"""``hapdata eval``: measure every result against its demonstration and write the report.

:func:`evaluate_results` reads the results directories (:mod:`hapdata.eval.collect`),
measures each result (:mod:`hapdata.eval.measure`) in a batch (one result's failure never
stops the others: it is reported in one line naming the file), summarises
(:mod:`hapdata.eval.summary`) and writes into ``OUT_DIR``:

=========================  ======================================================================
``metrics.csv``            one row per result: set, approach, episode, every metric,
                           the demonstration's own path metrics (``demo_*``)
``summary.csv``            one row per set, approach and metric: n, mean, se, median
``paired.csv``             with a baseline: per-episode differences to it, summarised, with
                           their bootstrap intervals and Wilcoxon signed-rank p-values
``intervals.csv``          bootstrap intervals of each approach's mean and median μ and
                           ‖F − F_demo‖₁
``summary.md``             the tables per set, the paired comparison, the figures
``cdf_mu.png``             CDF of μ per approach, one panel per set (the paper's Fig. CDF_mu)
``cdf_feature_diff.png``   CDF of the feature-count difference
``bar_mu.png``             mean μ ± standard error per approach and set (the paper's Fig. metric)
``report.json``            what was evaluated: inputs, options (the baseline, the bootstrap's
                           seed and resamples), counts, failures, the paired comparisons of
                           μ and ‖F − F_demo‖₁
=========================  ======================================================================
"""

from __future__ import annotations

import functools
import logging
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from hapdata import __version__
from hapdata.command_report import Failure
from hapdata.episode import Episode
from hapdata.errors import ConfigError, FileError
from hapdata.eval.bootstrap import BootstrapOptions
from hapdata.eval.catalog import (
    DEMONSTRATION,
    FEATURE_COUNT_COLUMNS,
    INTERVAL_METRICS,
    SUMMARY_METRICS,
)
from hapdata.eval.collect import ResultsDir, SetSource, SplitFilter, locate_episode, results_dirs
from hapdata.eval.markdown import p_value, percent, render, span
from hapdata.eval.measure import DEFAULT_OPTIONS, MeasureOptions, measure_result
from hapdata.eval.plots import bar_figure, cdf_figure, save_figure
from hapdata.eval.summary import intervals, paired, summarize
from hapdata.eval.wilcoxon import EXACT_MAX_N
from hapdata.executor import ExecutorKind, run_batch
from hapdata.files import write_json, write_text
from hapdata.manifest import claim_folder
from hapdata.mcapio import read_episode, read_result
from hapdata.progress import ProgressMode

log = logging.getLogger(__name__)

KEY_COLUMNS = ("test_set", "approach", "episode_id", "result_file", "episode_file")
REPORT_FORMAT = "hapdata.eval-report"
FIGURES = (("cdf_mu.png", "CDF of μ per approach and test set"),
           ("cdf_feature_diff.png", "CDF of the feature-count difference ‖F − F_demo‖₁"),
           ("bar_mu.png", "mean μ ± standard error"))


@dataclass(frozen=True)
class EvalOptions:
    """What ``hapdata eval`` does; saved in ``OUT_DIR/report.json``."""

    out_dir: Path
    """Folder of the report (created if missing)."""
    baseline: str | None = None
    """Approach every other is compared with episode by episode (None: no comparison).
    Named by the caller (``--baseline``); eval never picks one itself."""
    sets: SetSource = "parent"
    """Test-set labels: the results directory's parent folder name, or ``none`` (one set)."""
    split: SplitFilter | None = None
    """Keep only the results of a split part, labelled by the split's name."""
    episodes_dir: Path | None = None
    """Where to look for the episode files (by name) when the recorded paths do not exist."""
    measure: MeasureOptions = field(default_factory=MeasureOptions)
    """Resampling spacing and zone radii."""
    title: str = "hapdata evaluation"
    """Title of ``summary.md``."""
    notes: str = ""
    """Markdown put under the title of ``summary.md`` (what the report is for, what to look
    at; '' : none)."""
    bootstrap: BootstrapOptions = field(default_factory=BootstrapOptions)
    """Resamples, seed, level and method of the bootstrap intervals."""

    def to_dict(self) -> dict[str, Any]:
        return {"out_dir": str(self.out_dir), "baseline": self.baseline, "sets": self.sets,
                "split": None if self.split is None else
                {"dataset_dir": str(self.split.dataset_dir), "name": self.split.name,
                 "part": self.split.part},
                "episodes_dir": None if self.episodes_dir is None else str(self.episodes_dir),
                "spacing_m": self.measure.spacing_m, "intimate_m": self.measure.intimate_m,
                "personal_m": self.measure.personal_m, "title": self.title,
                "notes": self.notes, "bootstrap": self.bootstrap.to_dict()}


@dataclass(frozen=True)
class ResultRef:
    """One result to measure (an item of the batch; picklable)."""

    result_file: Path
    approach: str
    test_set: str
    episodes_dir: Path | None = None
    keep: frozenset[str] | None = None
    """Episode ids to keep (None: all); a result of another episode is skipped."""
    measure: MeasureOptions = DEFAULT_OPTIONS


@functools.lru_cache(maxsize=8)
def _cached_episode(key: tuple[str, int, int]) -> Episode:
    return read_episode(key[0], frames=False)


def _episode(path: Path) -> Episode:
    """Episodes are read once per worker while their approaches' results go by (the key
    holds the size and mtime too, so a rewritten file is read again)."""
    st = path.stat()
    return _cached_episode((str(path), st.st_size, st.st_mtime_ns))


def measure_file(ref: ResultRef) -> dict[str, Any] | None:
    """The ``metrics.csv`` row of one results file (None when ``keep`` excludes it)."""
    result = read_result(ref.result_file, tree=False)  # metrics never use the tree
    meta = result.metadata
    if ref.keep is not None and meta.episode_id not in ref.keep:
        return None
    episode_file = locate_episode(meta.episode_file, ref.result_file, ref.episodes_dir,
                                  meta.episode_sha256)
    episode = _episode(episode_file)
    if episode.episode_id != meta.episode_id:
        raise FileError(ref.result_file, f"planned on episode {meta.episode_id!r}, but "
                                         f"{episode_file} holds {episode.episode_id!r}")
    try:
        measured = measure_result(result, episode, ref.measure, approach=ref.approach)
    except ValueError as exc:  # a geometry the metrics cannot take (e.g. mismatched grids)
        raise FileError(ref.result_file, f"cannot measure: {exc}") from exc
    return {"test_set": ref.test_set, "approach": measured.approach,
            "episode_id": measured.episode_id, "result_file": str(ref.result_file),
            "episode_file": str(episode_file), **measured.values}


def check_one_result_per_episode(rows: list[dict[str, Any]]) -> None:
    """Refuse two results of one episode in one approach: results directories are searched
    recursively, and a folder holding several approaches' directories (``results/set1``
    given for ``results/set1/*``) would otherwise be measured as one approach."""
    seen: dict[tuple[str, str, str], str] = {}
    for r in rows:
        key = (r["test_set"], r["approach"], r["episode_id"])
        first = seen.setdefault(key, r["result_file"])
        if first != r["result_file"]:
            raise ConfigError(f"{r['result_file']}: a second result of episode "
                              f"{r['episode_id']!r} in approach {r['approach']!r} (the first "
                              f"is {first}); a results directory holds one approach: give "
                              f"each approach's own folder")


def column_order(columns: list[str]) -> list[str]:
    """Keys, the summary metrics, the feature counts, the rest, the demonstration's last."""
    first = [*KEY_COLUMNS, *(m.name for m in SUMMARY_METRICS), *FEATURE_COUNT_COLUMNS]
    head = [c for c in first if c in columns]
    rest = [c for c in columns if c not in head and not c.startswith("demo_")]
    return head + rest + [c for c in columns if c.startswith("demo_")]


@dataclass(frozen=True)
class EvalReport:
    """What :func:`evaluate_results` measured and wrote (a
    :class:`hapdata.command_report.Report`)."""

    out_dir: Path
    table: pd.DataFrame
    """``metrics.csv``: one row per result."""
    summary: pd.DataFrame
    """``summary.csv``."""
    paired: pd.DataFrame | None
    """``paired.csv`` (None without a baseline)."""
    dirs: tuple[ResultsDir, ...]
    files: tuple[Path, ...]
    """The files written, ``summary.md`` first."""
    failures: tuple[Failure, ...]
    """Each results file (or directory) that could not be evaluated."""
    skipped: int
    """Results left out by the split filter."""
    wall_s: float
    intervals: pd.DataFrame = field(default_factory=pd.DataFrame)
    """``intervals.csv`` (last, with a default: the fields before it are positional)."""

    @property
    def ok(self) -> bool:
        """True when every results file was evaluated."""
        return not self.failures

    def summary_lines(self) -> list[str]:
        """What the CLI prints: counts, mean μ per set and approach, where the report is."""
        t = self.table
        lines = [f"evaluated {len(t)} results of {t['approach'].nunique()} approaches in "
                 f"{t['test_set'].nunique()} test set(s) in {self.wall_s:.1f} s; "
                 f"{len(self.failures)} not evaluated"
                 + (f", {self.skipped} outside the split" if self.skipped else "")]
        mu = self.summary[(self.summary["metric"] == "mu_m") & (self.summary["n"] > 0)]
        lines += [f"  {r['test_set']}  {r['approach']}: μ {r['mean']:.3f} m "
                  f"(median {r['median']:.3f}, {r['n']} solved)" for r in mu.to_dict("records")]
        if self.paired is not None:
            pairs = self.paired[(self.paired["metric"] == "mu_m") & (self.paired["n"] > 0)]
            lines += [f"  {r['test_set']}  {r['approach']} vs {r['baseline']}: μ better on "
                      f"{percent(r['better_share'])} of {r['n']} episodes "
                      f"(CI {span(r['better_share_lo'], r['better_share_hi'], percent)}), "
                      f"Wilcoxon p {p_value(r['p_value'])}" for r in pairs.to_dict("records")]
        lines.append(f"report: {self.files[0]}")
        return lines


def evaluate_results(paths: Sequence[str | os.PathLike[str]], options: EvalOptions, *,
                     workers: int | None = 1, executor: ExecutorKind = "local",
                     address: str | None = None, progress: ProgressMode = "auto"
                     ) -> EvalReport:
    """Evaluate the results directories ``paths`` into ``options.out_dir``."""
    t0 = time.perf_counter()
    test_set = options.split.name if options.split is not None else None
    dirs = results_dirs(paths, sets=options.sets, test_set=test_set)
    keep = options.split.episode_ids() if options.split is not None else None
    failures = [Failure(str(d.path), f"{d.path}: no results files (*.mcap)")
                for d in dirs if not d.files]
    refs = [ResultRef(f, d.approach, d.test_set, options.episodes_dir, keep, options.measure)
            for d in dirs for f in d.files]
    if not refs:
        raise ConfigError(f"no results files in {', '.join(str(d.path) for d in dirs)}")
    for d in dirs:
        log.debug("%s: approach %s of set %s, %d results file(s)%s", d.path, d.approach,
                  d.test_set, len(d.files), f" ({d.description})" if d.description else "")
    batch = run_batch(measure_file, refs, workers=workers, executor=executor,
                      address=address, desc="eval", progress=progress)
    failures += [f.failure(str(f.item.result_file)) for f in batch.failed]
    rows = [r for r in batch.done if r is not None]
    if not rows:
        raise ConfigError("nothing to evaluate: " + (failures[0].error if failures else
                                                     "the split filter kept no result"))
    check_one_result_per_episode(rows)
    table = pd.DataFrame(rows)
    table = table[column_order(list(table.columns))]
    if options.baseline is not None and options.baseline not in set(table["approach"]):
        names = ", ".join(dict.fromkeys(table["approach"]))
        raise ConfigError(f"--baseline {options.baseline!r}: no such approach ({names})")
    summary = summarize(table, baseline=options.baseline)
    pairs = (paired(table, options.baseline, bootstrap=options.bootstrap)
             if options.baseline is not None else None)
    spread = intervals(table[table["approach"] != DEMONSTRATION], baseline=options.baseline,
                       bootstrap=options.bootstrap)
    lines = [f.error for f in failures]
    written = write_report(table, summary, pairs, spread, dirs=dirs, options=options,
                           failures=lines)
    skipped = len(batch.done) - len(rows)
    write_json(options.out_dir / "report.json", {
        "format": REPORT_FORMAT, "version": 1, "hapdata_version": __version__,
        "options": options.to_dict(),
        "inputs": [{"path": str(d.path), "approach": d.approach, "test_set": d.test_set,
                    "description": d.description, "results": len(d.files)} for d in dirs],
        "evaluated": len(rows), "skipped_by_split": skipped, "failures": lines,
        "files": [p.name for p in written],
        "statistics": statistics_record(options),
        "comparisons": comparison_records(pairs)})
    return EvalReport(options.out_dir, table, summary, pairs, tuple(dirs),
                      (*written, options.out_dir / "report.json"), tuple(failures), skipped,
                      time.perf_counter() - t0, spread)


def statistics_record(options: EvalOptions) -> dict[str, Any]:
    """How the report's intervals and tests were computed (``report.json``'s
    ``statistics``)."""
    b = options.bootstrap
    return {
        "baseline": options.baseline,
        "baseline_chosen_by": "the caller (--baseline / EvalOptions.baseline)",
        "paired_over": "per set, the episodes both the approach and the baseline solved",
        "bootstrap": {**b.to_dict(), "statistics": ["mean", "median"],
                      "generator": f"numpy.random.default_rng({b.seed}), fresh per interval",
                      "paired": "the per-episode differences resampled"},
        "share_interval": "Wilson score",
        "wilcoxon": {"alternative": "two-sided", "zero_method": "wilcox (zeros dropped)",
                     "exact_max_n": EXACT_MAX_N,
                     "exact_when": f"n <= {EXACT_MAX_N}, no ties, no zeros",
                     "otherwise": "normal approximation, tie-corrected variance, "
                                  "continuity correction 0.5"},
        "multiple_comparisons": "p_holm: Holm over the approaches of one set and metric; "
                                "p_value uncorrected"}


def comparison_records(pairs: pd.DataFrame | None) -> list[dict[str, Any]]:
    """The paired rows of :data:`INTERVAL_METRICS` as records (``write_json`` writes NaN as
    null)."""
    if pairs is None:
        return []
    part = pairs[pairs["metric"].isin(INTERVAL_METRICS)]
    return [{str(k): v for k, v in r.items()} for r in part.to_dict("records")]


def write_csv(path: Path, table: pd.DataFrame) -> Path:
    """CSV with a header, no index; floats to 10 significant digits, NaN as empty;
    atomically."""
    return write_text(path, table.to_csv(index=False, float_format="%.10g"))


def approach_descriptions(dirs: Sequence[ResultsDir]) -> dict[str, str]:
    """One line per approach: its description, or one per set where they differ (a model
    per set)."""
    by: dict[str, dict[str, str]] = {}
    for d in dirs:
        by.setdefault(d.approach, {})[d.test_set] = d.description
    return {a: next(iter(sets.values())) if len(set(sets.values())) == 1
            else "; ".join(f"{s}: {text}" for s, text in sets.items())
            for a, sets in by.items()}


def write_report(table: pd.DataFrame, summary: pd.DataFrame, pairs: pd.DataFrame | None,
                 spread: pd.DataFrame, *, dirs: list[ResultsDir], options: EvalOptions,
                 failures: list[str]) -> list[Path]:
    """Write the tables, figures and ``summary.md``; return the paths (``summary.md``
    first)."""
    out = options.out_dir
    claim_folder(out, "eval", command="hapdata eval")
    base = options.baseline
    files = [write_csv(out / "metrics.csv", table), write_csv(out / "summary.csv", summary)]
    if pairs is not None:
        files.append(write_csv(out / "paired.csv", pairs))
    files.append(write_csv(out / "intervals.csv", spread))
    planned = table[table["approach"] != DEMONSTRATION]
    figures = (cdf_figure(planned, "mu_m", "μ to the demonstration (m)", baseline=base),
               cdf_figure(planned, "feature_diff_m", "feature-count difference ‖F − F_demo‖₁ "
                          "(m)", baseline=base),
               bar_figure(planned, "mu_m", "mean μ (m)", baseline=base,
                          title="μ to the demonstration (± SE)"))
    for (name, _), fig in zip(FIGURES, figures, strict=True):
        files.append(save_figure(fig, out / name))
    descriptions = approach_descriptions(dirs)
    md = render(summary, pairs, baseline=base, descriptions=descriptions,
                figures=FIGURES, failures=failures, title=options.title,
                notes=options.notes, intervals=spread, bootstrap=options.bootstrap)
    return [write_text(out / "summary.md", md), *files]
