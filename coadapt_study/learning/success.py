"""When a run counts as having learned the task: the success test and the two endpoints built on it.

Paper §III: a test episode is deterministic and autonomous (no human attached), and it succeeds when
the mean absolute error between the reference and the measured contact force is at most
``learning.evaluation.success_threshold`` of the mean reference force (:func:`is_successful_test`).

A run tests on the protocol's schedule and gives a list of (episode, passed) pairs in episode order.
Two endpoints are read from it, and every command uses these two functions for them:

* ``episodes_to_first_success`` (:func:`episodes_to_first_success`): the episode of the first test that
  passed;
* ``episodes_to_sustained_success`` (:func:`episodes_to_sustained_success`): the episode of the first
  test of a run of ``k + 1`` consecutive passing tests, ``k`` being ``learning.evaluation.sustain_tests``.
  It is never before the first success, and with ``k = 0`` it is the first success.

A run that ends (at its cap) inside a run of passes shorter than ``k + 1`` has not reached the sustained
endpoint: it is censored there, like a run that never passed.

Pure (no simulator, no torch), so the analysis shares it without importing the learning stack: the arm
runs, PPO-only and retraining runs and the participants' probe tests are all scored by it.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from coadapt_study.errors import CoadaptError

#: The names of the two endpoints, as record fields and table columns.
FIRST_SUCCESS = "episodes_to_first_success"
SUSTAINED_SUCCESS = "episodes_to_sustained_success"
ENDPOINTS: tuple[str, ...] = (FIRST_SUCCESS, SUSTAINED_SUCCESS)
#: Each endpoint in words (figure titles, reports) and as a short file-name slug.
ENDPOINT_WORDS: dict[str, str] = {
    FIRST_SUCCESS: "episodes until the first successful test",
    SUSTAINED_SUCCESS: "episodes until the first of sustain_tests + 1 consecutive successful tests",
}
ENDPOINT_SLUGS: dict[str, str] = {FIRST_SUCCESS: "first", SUSTAINED_SUCCESS: "sustained"}
#: The one name both endpoints once shared; a record or table that has it is refused.
RETIRED_NAME = "episodes_to_success"


def is_successful_test(force_mae_ratio: float, threshold: float, diverged: bool = False) -> bool:
    """The success test of one test episode (§III): not diverged, and the force MAE over the mean
    reference force (``force_mae_ratio``, dimensionless) at most ``threshold``. A NaN ratio fails."""
    return (not diverged) and bool(force_mae_ratio <= threshold)


def episodes_to_first_success(tests: Sequence[tuple[int, bool]]) -> int | None:
    """The episode of the first passing test in ``tests`` ((episode, passed) in episode order); None if
    none passed."""
    return next((episode for episode, ok in tests if ok), None)


def episodes_to_sustained_success(tests: Sequence[tuple[int, bool]], k: int) -> int | None:
    """The episode of the first test of the first run of ``k + 1`` consecutive passing tests in ``tests``
    ((episode, passed) in episode order); None if no such run is complete.

    Raises:
        ValueError: ``k`` is negative.
    """
    if k < 0:
        raise ValueError(f"sustain_tests must be >= 0, got {k}")
    start: int | None = None
    streak = 0
    for episode, ok in tests:
        if not ok:
            start, streak = None, 0
            continue
        if start is None:
            start = episode
        streak += 1
        if streak == k + 1:
            return start
    return None


def endpoint_words(endpoint: str, k: int | None = None) -> str:
    """``endpoint`` in words (:data:`ENDPOINT_WORDS`), with the run length ``k + 1`` written out when
    ``k`` is known."""
    words = ENDPOINT_WORDS[endpoint]
    return words if k is None else words.replace("sustain_tests + 1", str(k + 1))


def check_not_retired(keys: Iterable[str], where: str, error: type[CoadaptError]) -> None:
    """Refuse, in one line naming ``where``, a record or table that has :data:`RETIRED_NAME`.

    That name once meant the first passing test in the arm comparisons and the first test after which
    every later test passed in the baseline and the analysis; neither maps onto both endpoints, so
    such a folder is rerun rather than read.
    """
    if RETIRED_NAME in keys:
        raise error(
            f"{where}: has {RETIRED_NAME!r}, a name retired for the two endpoints {FIRST_SUCCESS!r} and "
            f"{SUSTAINED_SUCCESS!r}; rerun it with this version"
        )
