"""When a run counts as having learned the task: the definition of ``episodes_to_success``.

Pure (no simulator, no torch), so the analysis shares it without importing the learning stack: PPO-only
and retraining runs (:mod:`coadapt_study.ppo.baseline`) and the participants' probe tests
(:mod:`coadapt_study.analysis.outcomes`) are scored by the same rule.
"""

from __future__ import annotations


def episodes_to_success(tests: list[tuple[int, bool]]) -> int | None:
    """The episode of the first test after which every later test succeeded (None if the last failed).

    ``tests`` are (episode, success) pairs in episode order.
    """
    first = None
    for episode, ok in tests:
        if ok and first is None:
            first = episode
        elif not ok:
            first = None
    return first
