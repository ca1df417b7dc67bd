"""hapdata.train.medirl: a cost map learned end to end through RRT* (deep maximum-entropy IRL).

``hapdata train --objective medirl`` (:func:`~hapdata.train.medirl.trainer.train_medirl`,
exported by :mod:`hapdata.train`, with the planner of :mod:`hapdata.irl.medirl`): MSFCN8 with
the ``cost`` head outputs a positive cost map; each step plans ``K`` RRT* paths per sample
on it and back-propagates ``v_demo − mean v_plan``. See docs/medirl.md.

(This ``__init__`` holds only the settings, which :mod:`hapdata.train.config` imports; the
loop is in :mod:`~hapdata.train.medirl.trainer`.)
"""

from hapdata.train.medirl.config import (
    COST_RANGE,
    LOG_COST_RANGE,
    Mass,
    MedirlConfig,
    Visitations,
)

__all__ = ["COST_RANGE", "LOG_COST_RANGE", "Mass", "MedirlConfig", "Visitations"]
