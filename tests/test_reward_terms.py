"""The table of reward terms is the reward's one vocabulary: the reward, the records, the protocol and the
fake cohort follow it, and a new term is a table row, its computation and the protocol files.

The last test proves the second half on a copy of the package: it adds a term there (a row, a function,
the key in both shipped protocols and their regenerated JSON Schema) and runs the reward, a
record round trip through the recorder and the strict readers, and the fake cohort on that copy, in a
subprocess, so the copy (not this checkout) is what is imported.
"""

from __future__ import annotations

import filecmp
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from coadapt_study.learning.reward import TERM_FUNCTIONS, RewardTerms
from coadapt_study.protocol.learning import RewardConfig
from coadapt_study.recording.records import EPISODE_COLUMNS, RUN_CURVE_COLUMNS, STEP_COLUMNS
from coadapt_study.reward_terms import REWARD_TERMS, TERM_NAMES, reward_term

ROOT = Path(__file__).resolve().parents[1]
PROTOCOL_FILES = ("coadaptation.yaml", "coadaptation-easy.yaml")


def test_each_term_is_named_once_and_each_protocol_key_belongs_to_one_term() -> None:
    keys = [k for t in REWARD_TERMS for k in (t.config_key, *(s.key for s in t.settings))]
    assert len(set(TERM_NAMES)) == len(TERM_NAMES) and len(set(keys)) == len(keys)
    assert reward_term("r_band").config_key == "w_band"
    with pytest.raises(KeyError, match="r_nothing"):
        reward_term("r_nothing")


def test_the_reward_the_records_and_the_protocol_follow_the_table() -> None:
    assert RewardTerms._fields == TERM_NAMES
    assert set(TERM_FUNCTIONS) == set(TERM_NAMES)
    step = STEP_COLUMNS.index("reward") + 1
    assert tuple(STEP_COLUMNS[step : step + len(TERM_NAMES)]) == TERM_NAMES
    episode = EPISODE_COLUMNS.index("return") + 1
    assert tuple(EPISODE_COLUMNS[episode : episode + len(TERM_NAMES)]) == TERM_NAMES
    assert tuple(RUN_CURVE_COLUMNS[2 : 2 + len(TERM_NAMES)]) == TERM_NAMES
    config = RewardConfig.model_fields
    weights = [t.config_key for t in REWARD_TERMS]
    settings = [s.key for t in REWARD_TERMS for s in t.settings]
    assert list(config) == [*weights, *settings, "divergence_penalty"]
    for t in REWARD_TERMS:
        assert config[t.config_key].description == t.weight_description
        for s in t.settings:
            assert config[s.key].description == s.description


def test_a_term_setting_outside_the_tables_bounds_is_refused(protocol) -> None:
    from pydantic import ValidationError

    reward = protocol.learning.reward.model_dump()
    with pytest.raises(ValidationError, match="delta_position_m"):
        RewardConfig.model_validate(reward | {"delta_position_m": 2.0})  # the table's bound: <= 1 m
    with pytest.raises(ValidationError, match="band_sigma_n"):
        RewardConfig.model_validate(reward | {"band_sigma_n": 0.0})  # exclusive lower bound
    without = {k: v for k, v in reward.items() if k != "w_band"}
    with pytest.raises(ValidationError, match="w_band"):
        RewardConfig.model_validate(without)


#: The new term, as a maintainer would add it: its row in the table ...
NEW_ROW = """    RewardTerm(
        name="r_overshoot",
        equation="r_overshoot = -w6 max(F_z - F_ref, 0)",
        description="force-overshoot penalty term",
        unit="1",
        config_key="w_overshoot",
        weight_description="weight per N of contact force above the reference",
        settings=(),
        fake_weight=-0.005,
    ),
"""
#: Where a row goes: at the end of the table (the column order of the recorded files).
TABLE_END = "\n)\n\n#: The terms' names in column order."
#: ... its computation ...
NEW_FUNCTION = """

@term("r_overshoot")
def _overshoot(c: RewardConfig, q: TickQuantities) -> float:
    return -c.w_overshoot * max(q.f_meas_n - q.f_ref_n, 0.0)
"""
#: ... and its key in the protocol files.
NEW_KEY = "    w_overshoot: 0.5\n"

#: What runs on the copy: the reward, a session's records through the recorder and the strict readers,
#: and the fake cohort (whose files the readers accept as well).
RUN_ON_COPY = """
import json, sys
from pathlib import Path

import coadapt_study
from coadapt_study.learning.reward import RewardFunction, RewardTerms
from coadapt_study.protocol.loader import shipped_protocol
from coadapt_study.protocol.json_schema import protocol_json_schema
from coadapt_study.recording.readers import read_episodes, read_steps
from coadapt_study.recording.records import RUN_CURVE_FILE
from coadapt_study.testing.fake_cohort import generate_cohort
import pandas as pd

root, out = Path(sys.argv[1]), Path(sys.argv[2])
assert Path(coadapt_study.__file__).resolve().is_relative_to(root), coadapt_study.__file__

protocol = shipped_protocol()
terms = RewardFunction(protocol.learning.reward).terms(60.0, 64.0, 0.0, 0.0, 0.0, 0.0)
assert RewardTerms._fields[-1] == "r_overshoot"
assert terms.r_overshoot == -0.5 * 4.0
assert terms.total == sum(terms)
schema = protocol_json_schema()["$defs"]["RewardConfig"]
assert "w_overshoot" in schema["required"], schema["required"]

cohort = generate_cohort(out, participants=2, tasks=1, episodes=2, steps=20, seed=1,
                         baseline_seeds=1, baseline_episodes=4, end_early=False, retrain=False)
folder = cohort.data / cohort.participants[0]
episodes = read_episodes(folder)
columns = list(episodes.columns)
assert columns[columns.index("r_band") + 1] == "r_overshoot", columns
steps = read_steps(folder, 1, "human", 1)
assert "r_overshoot" in steps.columns
assert abs(float(steps["r_overshoot"].sum()) - float(episodes["r_overshoot"].iloc[0])) < 1e-9
assert (steps["r_overshoot"] <= 0).all() and (steps["r_overshoot"] < 0).any()
curve = pd.read_csv(cohort.baseline / "T1-s0" / RUN_CURVE_FILE)
assert list(curve.columns)[list(curve.columns).index("r_band") + 1] == "r_overshoot"
print(json.dumps({"terms": RewardTerms._fields, "episode_columns": columns}))
"""


def _copy_checkout(dest: Path) -> None:
    """The package and the shipped protocols; links stay links (``coadapt_study/data/protocols`` is one to
    ``protocols/``, so the installed package ships the same files)."""
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    shutil.copytree(ROOT / "coadapt_study", dest / "coadapt_study", ignore=ignore, symlinks=True)
    shutil.copytree(ROOT / "protocols", dest / "protocols", ignore=ignore, symlinks=True)


def _changed_files(before: Path, after: Path) -> list[str]:
    """The files of ``after`` that differ from (or are missing in) ``before``, relative paths (links to
    folders not followed: what they point to is counted where it lies)."""
    changed = []
    for folder, dirs, files in os.walk(after):
        dirs[:] = [d for d in dirs if d != "__pycache__"]
        for name in files:
            path = Path(folder) / name
            rel = path.relative_to(after)
            if not (before / rel).is_file() or not filecmp.cmp(before / rel, path, shallow=False):
                changed.append(str(rel))
    return sorted(changed)


def test_a_new_term_is_a_table_row_its_computation_and_the_protocol_files(tmp_path: Path) -> None:
    copy = tmp_path / "checkout"
    _copy_checkout(copy)
    package = copy / "coadapt_study"
    table = package / "reward_terms.py"
    text = table.read_text(encoding="utf-8")
    assert text.count(TABLE_END) == 1
    table.write_text(text.replace(TABLE_END, "\n" + NEW_ROW.rstrip("\n") + TABLE_END), encoding="utf-8")
    with (package / "learning" / "reward.py").open("a", encoding="utf-8") as f:
        f.write(NEW_FUNCTION)
    protocols = copy / "protocols"
    assert (package / "data" / "protocols").resolve() == protocols.resolve()  # one set of files
    for name in PROTOCOL_FILES:
        path = protocols / name
        text = path.read_text(encoding="utf-8")
        anchor = "    divergence_penalty:"
        assert text.count(anchor) == 1, path
        path.write_text(text.replace(anchor, NEW_KEY + anchor), encoding="utf-8")
    env = {**os.environ, "PYTHONPATH": str(copy)}
    schema = subprocess.run(
        [sys.executable, "-m", "coadapt_study", "protocol", "schema"],
        cwd=copy,
        env=env,
        capture_output=True,
        text=True,
        check=True,
        timeout=300,
    )
    (protocols / "coadaptation.schema.json").write_text(schema.stdout, encoding="utf-8")

    run = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(RUN_ON_COPY), str(copy), str(tmp_path / "cohort")],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    assert '"r_overshoot"' in run.stdout

    reference = tmp_path / "reference"
    _copy_checkout(reference)
    assert _changed_files(reference, copy) == [
        "coadapt_study/learning/reward.py",
        "coadapt_study/reward_terms.py",
        "protocols/coadaptation-easy.yaml",
        "protocols/coadaptation.schema.json",
        "protocols/coadaptation.yaml",
    ]
