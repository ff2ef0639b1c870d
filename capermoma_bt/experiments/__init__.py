"""capermoma_bt.experiments: trial specs and results, campaigns and their runner, reports and plots.

Modules: :mod:`.results` (TrialSpec, TrialResult, StageTime, stage attribution, JSON, CSV),
:mod:`.campaign` (exp1/exp2/exp3/random and ``run_campaign``), :mod:`.report` and :mod:`.plots`
(``capermoma report``), :mod:`.thesis` (the thesis' numbers), :mod:`.oracle` (the oracle's lower
bound), :mod:`.cli` (``capermoma bench`` and ``capermoma report``). The trial function of real runs
is ``capermoma_bt.experiments.trial:run_trial_spec``.
"""
