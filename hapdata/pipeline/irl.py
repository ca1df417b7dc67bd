"""The IRL baselines of an experiment: RTIRL and RLT learn the social cost's weights on a
set's learning part (``hapdata irl fit``), and uniform RRT* plans on them.

Each method is a step of its own (``irl-<set>-<method>``), its run folder
``models/<set>-<method>/`` (:meth:`~hapdata.pipeline.setup.Layout.irl_model`); an
interrupted step resumes its run exactly. Their approaches (:data:`IRL_APPROACHES`) plan
with ``hapdata plan --model`` on that folder, as :func:`hapdata.pipeline.experiment.plan_step`
does for every approach.
"""

from __future__ import annotations

from typing import Any

from hapdata.pipeline.medirl import medirl_step
from hapdata.pipeline.setup import Approach, Layout, RunOptions
from hapdata.pipeline.steps import StepRecord, Steps

IRL_APPROACHES = (
    Approach("rtirl-rrtstar", "social", False, irl="rtirl"),
    Approach("rlt-rrtstar", "social", False, irl="rlt"),
)
"""The paper's IRL baselines: uniform RRT* on the weights RTIRL and RLT learned."""


def irl_step(steps: Steps, layout: Layout, test_set: str, method: str, *, split: str,
             options: RunOptions, upstream: str) -> StepRecord:
    """Learn the weights of ``method`` on the learning part of ``split`` (resuming a run
    interrupted before); ``medirl``: the cost map (:mod:`hapdata.pipeline.medirl`)."""
    if method == "medirl":
        return medirl_step(steps, layout, test_set, split=split, options=options,
                           upstream=upstream)
    run_dir = layout.irl_model(test_set, method)

    def work() -> dict[str, Any]:
        from hapdata.irl import IRLConfig, fit

        config = IRLConfig(dataset_dir=str(layout.episodes), split=split,
                           run_dir=str(run_dir), method=method,  # type: ignore[arg-type]
                           epochs=options.irl_epochs, iterations=options.irl_iterations,
                           seed=options.seed, val_fraction=options.val_fraction)
        resume = (run_dir / "state.json").is_file()
        result = fit(config, resume=resume, workers=options.workers, progress=options.progress,
                     on_update=lambda r: steps.say(
                         f"       {method} update {int(r.row['update'])}/{r.updates}: "
                         f"|dF| {r.row['dF_l1']:.3f} m, validation mu "
                         f"{r.row['val_mu_m']:.3f} m ({r.row['seconds']:.0f} s)"))
        return {"run_dir": str(run_dir), "method": method,
                "weights": result.weights.to_dict(), "updates": result.updates_done,
                "learning_episodes": len(result.parts.train),
                "validation_episodes": len(result.parts.val),
                "final_val_mu_m": result.history[-1]["val_mu_m"]}

    return steps.run(f"irl-{test_set}-{method}",
                     {"split": split, "method": method, "upstream": upstream,
                      **options.irl_params()}, work,
                     expect=[run_dir / "social_cost.json"])
