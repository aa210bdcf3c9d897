"""The PPO machinery: co-adaptive PPO, the episode trainer, test episodes and the baseline runs.

It learns on the RL problem of :mod:`coadapt_study.learning` (the env, its actions, observation and
reward) and never the other way round: nothing in :mod:`coadapt_study.learning` imports this package.
"""
