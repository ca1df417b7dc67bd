"""One test set of an experiment, as the paper runs it: train the FCN on the set's learning
part, then plan on its test part with every approach, each a step of its own.

What an experiment is (its approaches, options and folder layout) is
:mod:`hapdata.pipeline.setup`'s; the IRL and medirl steps are in :mod:`hapdata.pipeline.irl`
and :mod:`hapdata.pipeline.medirl`, which :func:`run_set` calls.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hapdata.errors import ConfigError
from hapdata.pipeline.irl import irl_step
from hapdata.pipeline.setup import (
    PAPER_APPROACHES,
    Approach,
    Layout,
    RunOptions,
    init_digest,
    part_files,
)
from hapdata.pipeline.steps import StepRecord, Steps
from hapdata.references import sha256_file


def train_step(steps: Steps, layout: Layout, test_set: str, *, split: str,
               options: RunOptions, upstream: str) -> StepRecord:
    """Train the FCN of ``test_set`` on the learning part of ``split`` (resuming a run
    interrupted before; its test part scored with the best weights at the end)."""
    run_dir = layout.model(test_set)

    def work() -> dict[str, Any]:
        from hapdata.dataset import load_split
        from hapdata.dataset.parts import NO_PART, VAL_NAMES
        from hapdata.irl.planned_training import fit
        from hapdata.model.config import ModelConfig
        from hapdata.model.loading import load_weights
        from hapdata.train import SelectionConfig, TrainConfig

        # The network of the weights it starts from, as `hapdata train --init-from` takes it
        # (the default's ladder stays a ladder; an MSFCN8 start stays MSFCN8).
        model = (load_weights(options.init_from).model_config if options.init_from
                 else ModelConfig())

        # A validation part shrunk to nothing (a small --n of a recipe): carve one instead.
        parts = load_split(layout.episodes, split)
        empty_val = any(name in parts and not parts[name] for name in VAL_NAMES)
        config = TrainConfig.build(dataset_dir=str(layout.episodes), split=split,
                             run_dir=str(run_dir), epochs=options.epochs,
                             batch_size=options.batch_size, seed=options.seed,
                             device=options.device,
                             threads=options.threads, val_fraction=options.val_fraction,
                             val_part=NO_PART if empty_val else "",
                             init_from=options.init_from, patience=options.patience,
                             model=model,
                             selection=(SelectionConfig(**options.selection())
                                        if options.select_by == "mu"
                                        else SelectionConfig()))
        resume = (run_dir / "config.json").is_file()
        result = fit(config, resume=resume, progress=options.progress,
                     workers=options.workers, on_epoch=lambda e: steps.say(
                         f"       epoch {int(e.row['epoch'])}/{e.epochs}: train loss "
                         f"{e.row['train_loss']:.5f}, val loss {e.row['val_loss']:.5f}"
                         + (f", val μ {e.row['val_mu_m']:.3f} m" if "val_mu_m" in e.row
                            else "")
                         + f" ({e.row['seconds']:.0f} s){' *best' if e.best else ''}"))
        test = result.test.scores if result.test is not None else {}
        return {"run_dir": str(run_dir), "epochs": result.epochs_done,
                "best_epoch": result.best_epoch, "selected_by": options.select_by,
                "best_val_loss" if options.select_by == "loss" else "best_val_mu_m":
                    result.best_val_loss,
                "train_episodes": len(result.parts.train),
                "val_episodes": len(result.parts.val),
                "test_episodes": len(result.parts.test), "test_mse": test.get("mse"),
                "runtime": result.runtime, "weights_sha256": init_digest(str(run_dir))}

    params: dict[str, Any] = {"split": split, "upstream": upstream, **options.train_params()}
    if options.init_from:  # new starting weights under the same name re-run the training
        params["init_sha256"] = init_digest(options.init_from)
    return steps.run(f"train-{test_set}", params, work,
                     expect=[run_dir / "best.json", run_dir / "best.safetensors"])


def plan_step(steps: Steps, layout: Layout, test_set: str, approach: Approach, *,
              episodes: Sequence[Path], options: RunOptions, model: StepRecord | None,
              upstream: str, published: Path | None = None) -> StepRecord:
    """Plan every test episode of ``test_set`` with ``approach`` (a published approach on
    the model file ``published``)."""
    out = layout.results(test_set, approach.name)
    run_dir: str | None = None
    digest: str | None = None
    if approach.uses_model and approach.published:
        if published is None:
            raise ConfigError(f"{approach.name} needs the published model of {test_set}")
        run_dir, digest = str(published), sha256_file(published)
    elif approach.uses_model or approach.irl:
        if model is None:
            raise ConfigError(f"{approach.name} needs a trained model")
        run_dir, digest = model.outputs["run_dir"], model.digest

    def work() -> dict[str, Any]:
        from hapdata.plan.batch import make_options, plan_episodes

        plan_options = make_options(out, model=run_dir, cost=approach.cost, bias=bias,
                                    iterations=options.iterations, time_s=options.time_s,
                                    seed=options.seed, device="cpu",
                                    description=approach.description,
                                    **(prediction if approach.uses_model else {}))
        report = plan_episodes(list(episodes), plan_options, workers=options.workers,
                               progress=options.progress)
        solved = sum(p.success for p in report.done)
        steps.say(f"       {approach.name}: {len(report)} planned, {solved} solved, "
                  f"{report.n_failed} failed ({report.wall_s:.1f} s)")
        return {"results_dir": str(out), "planned": len(report), "solved": solved,
                "failed": [f.error for f in report.failures], "incomplete": not report.ok}

    bias = options.bias if approach.uses_model else 0.0
    prediction: dict[str, Any] = {"prediction_scale": options.prediction_scale,
                                  "prediction_alpha": options.alpha}
    params = {"approach": approach.record(), "episodes": [str(p) for p in episodes],
              "model": digest, "upstream": upstream, **options.plan_params(), "bias": bias}
    return steps.run(f"plan-{test_set}-{approach.name}", params, work,
                     expect=[out / p.name for p in episodes])


def run_set(steps: Steps, layout: Layout, test_set: str, *, split: str, options: RunOptions,
            upstream: str, approaches: Sequence[Approach] = PAPER_APPROACHES,
            test_part: str = "test", published: Path | None = None) -> list[StepRecord]:
    """Train on ``split`` (the FCN, and the IRL learners its approaches name) and plan on
    its ``test_part`` with every approach (the published ones on the model file
    ``published``)."""
    model = (train_step(steps, layout, test_set, split=split, options=options,
                        upstream=upstream)
             if any(a.uses_model and not a.published for a in approaches) else None)
    learned: dict[str, StepRecord] = {}
    for method in dict.fromkeys(a.irl for a in approaches if a.irl):
        learned[method] = irl_step(steps, layout, test_set, method, split=split,
                                   options=options, upstream=upstream)
    episodes = part_files(layout.episodes, split, test_part)
    if not episodes:
        raise ConfigError(f"split {split!r} has no {test_part!r} episodes to plan on")
    return [*([model] if model is not None else []), *learned.values(),
            *(plan_step(steps, layout, test_set, a, episodes=episodes, options=options,
                        model=learned[a.irl] if a.irl else model, upstream=upstream,
                        published=published)
              for a in approaches)]
