"""hapdata.train.medirl: a cost map learned end to end through RRT* (deep maximum-entropy IRL).

``hapdata train --objective medirl`` (:func:`hapdata.train.medirl.trainer.train_medirl`,
exported by :mod:`hapdata.train`, with the planner of :mod:`hapdata.irl.medirl`): MSFCN8 with
a cost head outputs a positive cost map; each step plans ``K`` RRT* paths per sample on it
and back-propagates ``v_demo − mean v_plan``. Its settings are
:class:`hapdata.train.config.MedirlConfig`; its starting weights :mod:`~.init`. See
docs/medirl.md.
"""
