"""``coadapt simulate`` and ``coadapt power``: the whole study in silico with a synthetic cohort
(sessions, baselines, retraining, analysis, the reproduction report) and the pools of the power analysis."""
