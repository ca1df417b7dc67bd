"""hapdata.irl: the paper's IRL baselines, learning the social cost's weights from demonstrations.

``fit(IRLConfig(dataset_dir, split, run_dir, method="rtirl"|"rlt"))`` runs ``hapdata irl
fit``: RTIRL (maximum-entropy IRL with RRT* in place of the MDP, Pérez-Higueras et al.,
ICSR 2016) or RLT (maximum-margin planning with RRT*, Shiarlis et al., ICRA 2017) on the
five social features of :mod:`hapdata.social`, as the authors ran them
(:mod:`~hapdata.irl.learn`). The run folder ends with ``social_cost.json``, which
``hapdata plan --model RUN_DIR`` plans on (:mod:`hapdata.model.social`). The plans of each
update go through the executor (local processes or Ray, the same weights either way).
See docs/irl.md.
"""

from hapdata.irl.config import DEFAULT_ITERATIONS, METHODS, PAPER_BATCH, IRLConfig, load_config
from hapdata.irl.demos import Demonstration, IRLError, load_demonstration
from hapdata.irl.learn import IRLResult, UpdateRecord, fit, initial_weights, step
from hapdata.irl.plans import PlanCounts, PlanSettings, PlanTask, plan_demonstration

__all__ = [
    "DEFAULT_ITERATIONS",
    "METHODS",
    "PAPER_BATCH",
    "Demonstration",
    "IRLConfig",
    "IRLError",
    "IRLResult",
    "PlanCounts",
    "PlanSettings",
    "PlanTask",
    "UpdateRecord",
    "fit",
    "initial_weights",
    "load_config",
    "load_demonstration",
    "plan_demonstration",
    "step",
]
