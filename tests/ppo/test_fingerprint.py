"""The PPO path reproduces its recorded fingerprint bit for bit (tests/ppo/fingerprint_training.py)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch as th

from tests.ppo.fingerprint_training import cpu_kind, digests, runs

RECORD = Path(__file__).parent / "data" / "fingerprint.json"


def test_the_training_runs_reproduce_the_recorded_fingerprint_bit_for_bit():
    record = json.loads(RECORD.read_text())
    if record["cpu"] != cpu_kind():
        pytest.skip(
            f"recorded on {record['cpu']}, this is {cpu_kind()}: results are bit-identical per CPU kind"
        )
    threads = th.get_num_threads()
    th.set_num_threads(record["threads"])
    try:
        got = digests(runs())
    finally:
        th.set_num_threads(threads)
    assert sorted(got) == sorted(record["arrays"])
    differ = [k for k in got if got[k] != record["arrays"][k]]
    assert differ == [], f"{len(differ)} of {len(got)} arrays differ, e.g. {differ[:5]}"
