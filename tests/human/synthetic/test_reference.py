"""The synthetic participant reproduces, exactly, the traces recorded before it was split into parts.

``data/synthetic_reference.npz`` holds closed-loop runs (real env) of the single-class model of commit
fbf0a63: every call made on the participant and everything it produced. Replaying the calls on today's
participant must give the same press force on every read (float64 ``==``), the same buttons, the same
experience records, source scores and questionnaire answers (see ``reference.py``).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.human.synthetic.reference import CASES, load_reference, replay

REFERENCE = load_reference()


def test_the_stored_reference_holds_every_case_and_both_end_early_rules():
    assert len(REFERENCE) == len(CASES)
    assert sum(int(c["buttons"][:, 1].sum()) for c in REFERENCE) >= 2  # it ended early in the reference


@pytest.mark.parametrize(
    "index", range(len(CASES)), ids=[f"{c.persona}-{c.protocol}-{c.seed}" for c in CASES]
)
def test_replaying_the_recorded_calls_gives_the_recorded_outputs_exactly(index):
    case = REFERENCE[index]
    out = replay(case)
    np.testing.assert_array_equal(out["forces"], case["forces"])
    np.testing.assert_array_equal(out["buttons"], case["buttons"])
    assert out["experience"] == json.loads(str(case["experience"]))
    assert out["answers"] == json.loads(str(case["answers"]))
    assert out["scores"] == json.loads(str(case["scores"]))
