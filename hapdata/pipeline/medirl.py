"""The deep maximum-entropy IRL approach of an experiment: a cost map learned through RRT*
(``hapdata train --objective medirl``, docs/medirl.md) on a set's learning part, and uniform
RRT* planning on it.

One step per set (``irl-<set>-medirl``, reached through :func:`hapdata.pipeline.irl.irl_step`
as the other learners), its run folder ``models/<set>-medirl/``; an interrupted step resumes
its run exactly. :data:`MEDIRL_APPROACH` plans with ``hapdata plan --model`` on that folder,
which recognises a learned cost map by its run's objective.
"""

from __future__ import annotations

from typing import Any

from hapdata.pipeline.setup import Approach, Layout, RunOptions, init_digest
from hapdata.pipeline.steps import StepRecord, Steps

MEDIRL_APPROACH = Approach("medirl-rrtstar", "social", False, irl="medirl",
                           description="learned cost map (medirl)")
"""Uniform RRT* on the cost map the medirl objective learned."""


def medirl_step(steps: Steps, layout: Layout, test_set: str, *, split: str,
                options: RunOptions, upstream: str) -> StepRecord:
    """Learn the cost map of ``test_set`` on the learning part of ``split`` (resuming a run
    interrupted before)."""
    run_dir = layout.irl_model(test_set, "medirl")

    def work() -> dict[str, Any]:
        from hapdata.dataset import load_split
        from hapdata.dataset.parts import NO_PART, VAL_NAMES
        from hapdata.irl.planned_training import fit_medirl
        from hapdata.model.config import ModelConfig
        from hapdata.train import MedirlConfig, TrainConfig

        # A validation part shrunk to nothing (a small --n of a recipe): carve one instead,
        # as the FCN's training step does.
        parts = load_split(layout.episodes, split)
        empty_val = any(name in parts and not parts[name] for name in VAL_NAMES)
        config = TrainConfig.build(dataset_dir=str(layout.episodes), split=split,
                             run_dir=str(run_dir), objective="medirl",
                             model=ModelConfig(head="cost"), epochs=options.medirl_epochs,
                             batch_size=options.batch_size, seed=options.seed, device="cpu",
                             precision="fp32", threads=options.threads,
                             val_fraction=options.val_fraction,
                             val_part=NO_PART if empty_val else "",
                             init_from=options.medirl_init_from,
                             medirl=MedirlConfig(iterations=options.medirl_iterations))
        resume = (run_dir / "last.json").is_file()
        result = fit_medirl(config, resume=resume, workers=options.workers,
                            progress=options.progress,
                            on_epoch=lambda e: steps.say(
                                f"       medirl epoch {int(e.row['epoch'])}/{e.epochs}: "
                                f"validation mu {e.row['val_loss']:.3f} m "
                                f"({e.row['seconds']:.0f} s){' *best' if e.best else ''}"))
        return {"run_dir": str(run_dir), "method": "medirl", "epochs": result.epochs_done,
                "best_epoch": result.best_epoch, "best_val_mu_m": result.best_val_loss,
                "learning_episodes": len(result.parts.train),
                "validation_episodes": len(result.parts.val)}

    params: dict[str, Any] = {"split": split, "method": "medirl", "upstream": upstream,
                              **options.medirl_params()}
    if options.medirl_init_from:  # new starting weights under the same name re-run it
        params["init_sha256"] = init_digest(options.medirl_init_from)
    return steps.run(f"irl-{test_set}-medirl", params, work,
                     expect=[run_dir / "best.json", run_dir / "best.safetensors"])
