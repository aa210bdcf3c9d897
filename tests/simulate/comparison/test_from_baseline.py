"""The ``ppo_only`` arm is the first part of the PPO-only baseline run of the same task and seed.

Measured, not assumed: each case trains the baseline (``run_baseline``) and the arm (``run_arm``) from
scratch and compares their tests bit for bit, then checks that the outcome read from the baseline's run
folder is the arm's own.
"""

from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path

import pytest
import yaml

from coadapt_study.ppo.baseline import run_baseline
from coadapt_study.protocol.loader import default_protocol_path, load_protocol, repo_protocols_dir
from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.simulate.comparison.from_baseline import arm_from_baseline
from coadapt_study.simulate.comparison.run import ArmJob, run_arm


def _protocol(folder: Path, source: str, until: int, every: int) -> Path:
    """A copy of a shipped protocol with 2-s episodes and another test schedule (consent file beside it)."""
    src = repo_protocols_dir() / source
    data = yaml.safe_load(src.read_text())
    for t in (1, 2, 3):
        data["tasks"][f"task{t}"]["duration_s"] = 2.0
    data["learning"]["evaluation"]["test_every_episode_until"] = until
    data["learning"]["evaluation"]["test_every_episodes"] = every
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(src.parent / data["study"]["consent"]["file"], folder / data["study"]["consent"]["file"])
    out = folder / source
    out.write_text(yaml.safe_dump(data, sort_keys=False))
    return out


@pytest.mark.parametrize(
    ("source", "task", "seed", "cap", "until", "every"),
    [
        # the easy regime: PPO alone succeeds within a few episodes; in Task 1 it holds it, so the arm
        # stops at its sustained success before the cap, in Task 2 it trains on to the cap
        ("coadaptation-easy.yaml", 1, 0, 8, 100, 5),
        ("coadaptation-easy.yaml", 2, 1, 8, 100, 5),
        # the paper's regime: no success within the cap; tests after 1, 2, 4, and the baseline's
        # extra test after its last episode (5, off the schedule) is not the arm's
        ("coadaptation.yaml", 1, 2, 5, 2, 2),
    ],
    ids=["easy-T1-s0", "easy-T2-s1", "paper-T1-s2-off-schedule-cap"],
)
def test_the_ppo_only_arm_is_the_baseline_run_up_to_its_sustained_success(
    tmp_path, source, task, seed, cap, until, every
):
    path = _protocol(tmp_path / "protocols", source, until, every)
    proto = load_protocol(path)
    seen: list[tuple[int, float, bool]] = []  # the baseline's tests, as they happened (in memory)

    def record(episode: int, row: dict) -> None:
        if row["success"] != "":
            seen.append((episode, row["test_mae_ratio"], row["success"]))

    run_baseline(proto, task, cap, seed, tmp_path / "run", on_episode=record)
    arm = run_arm(ArmJob("ppo_only", task, f"P0{seed + 1}", seed, cap, ProtocolSource.of(path)))

    scheduled = [(e, r, ok) for e, r, ok in seen if e <= until or e % every == 0]
    k = proto.learning.evaluation.sustain_tests
    first = next((e for e, _, ok in scheduled if ok), None)
    # the run of k + 1 passes, by hand: the arm stops at its last test
    ends = [scheduled[i + k][0] for i in range(len(scheduled) - k)
            if all(ok for *_, ok in scheduled[i : i + k + 1])]  # fmt: skip
    last = ends[0] if ends else None
    expected = [(e, r) for e, r, _ in scheduled if last is None or e <= last]
    assert arm.tests == expected  # exact: the same doubles
    assert arm.episodes_to_first_success == first
    assert arm.episodes_to_sustained_success == (None if last is None else expected[-k - 1][0])
    assert arm.episodes_run == (cap if last is None else last)
    if source == "coadaptation-easy.yaml" and task == 1:
        assert k >= 1 and last is not None and last < cap  # the truncation is exercised
        assert arm.episodes_to_sustained_success >= first
    elif source == "coadaptation-easy.yaml":  # a first pass the run trained on from, not sustained by the cap
        assert first is not None and first < cap and last is None and arm.episodes_run == cap
    else:
        assert first is None and [e for e, *_ in seen] == [1, 2, 4, 5]
        assert [e for e, _ in arm.tests] == [1, 2, 4]

    derived = arm_from_baseline(
        "ppo_only", tmp_path / "run", task, seed, cap, proto.learning.evaluation, arm.unit
    )
    assert derived == dataclasses.replace(arm, seconds=0.0, source="baseline")


def _fake_run(
    folder: Path, tests: dict[int, tuple[float, bool]], episodes: int, summary: dict | None = None
) -> Path:
    """A baseline run folder with ``episodes`` curve rows, tests on the episodes of ``tests``."""
    folder.mkdir(parents=True)
    header = "episode,return,test_mae_n,test_mae_ratio,success"
    lines = [header]
    for e in range(1, episodes + 1):
        r, ok = tests.get(e, ("", ""))
        lines.append(f"{e},-1.0,,{r},{ok}")
    (folder / "learning_curve.csv").write_text("\n".join(lines) + "\n")
    meta = {"kind": "baseline", "task": 1, "seed": 0, "episodes": episodes} | (summary or {})
    (folder / "summary.json").write_text(json.dumps(meta))
    return folder


def test_a_success_only_at_the_baselines_off_schedule_last_test_is_not_the_arms(tmp_path):
    cfg = load_protocol(default_protocol_path()).learning.evaluation.model_copy(
        update={"test_every_episode_until": 0, "test_every_episodes": 5}
    )
    tests = {5: (0.5, False), 10: (0.2, False), 12: (0.05, True)}
    out = arm_from_baseline("ppo_only", _fake_run(tmp_path / "r", tests, 12), 1, 0, 12, cfg, "P01")
    assert out is not None
    assert out.tests == [(5, 0.5), (10, 0.2)] and out.episodes_run == 12
    assert out.episodes_to_first_success is None and out.episodes_to_sustained_success is None


def test_the_first_success_counts_even_if_a_later_test_fails(tmp_path):
    cfg = load_protocol(default_protocol_path()).learning.evaluation
    assert cfg.sustain_tests == 2
    tests = {1: (0.3, False), 2: (0.1, True), 3: (0.2, False), 4: (0.1, True)}
    out = arm_from_baseline("ppo_only", _fake_run(tmp_path / "r", tests, 4), 1, 0, 4, cfg, "P01")
    assert out is not None and (out.episodes_to_first_success, out.episodes_to_sustained_success) == (2, None)
    assert out.tests == [(1, 0.3), (2, 0.1), (3, 0.2), (4, 0.1)] and out.episodes_run == 4  # not sustained
    assert out.success and out.condition == "none" and out.human_episodes == 0


def test_the_arm_ends_at_the_last_test_of_its_run_of_k_plus_1_passes(tmp_path):
    cfg = load_protocol(default_protocol_path()).learning.evaluation  # k = 2
    tests = {1: (0.1, True), 2: (0.3, False), 3: (0.1, True), 4: (0.1, True), 5: (0.1, True), 6: (0.5, False)}
    out = arm_from_baseline("ppo_only", _fake_run(tmp_path / "r", tests, 8), 1, 0, 8, cfg, "P01")
    assert out is not None and (out.episodes_to_first_success, out.episodes_to_sustained_success) == (1, 3)
    assert [e for e, _ in out.tests] == [1, 2, 3, 4, 5] and out.episodes_run == 5 and out.sustain_tests == 2


@pytest.mark.parametrize(
    "case",
    ["no-summary", "other-seed", "other-task", "retrain", "shorter-cap", "missing-test", "missing-row"],
)
def test_a_baseline_that_cannot_stand_in_for_the_arm_gives_none(tmp_path, case):
    cfg = load_protocol(default_protocol_path()).learning.evaluation
    tests = {1: (0.3, False), 2: (0.2, False), 3: (0.15, False)}
    summary = {
        "other-seed": {"seed": 1},
        "other-task": {"task": 2},
        "retrain": {"kind": "retrain"},
        "shorter-cap": {"episodes": 2},
    }.get(case, {})
    if case == "missing-test":
        tests.pop(2)
    folder = _fake_run(tmp_path / "r", tests, 3, summary)
    if case == "no-summary":
        (folder / "summary.json").unlink()  # the run crashed before it finished
    if case == "missing-row":
        text = (folder / "learning_curve.csv").read_text().splitlines()
        (folder / "learning_curve.csv").write_text("\n".join(text[:-1]) + "\n")
    assert arm_from_baseline("ppo_only", folder, 1, 0, 3, cfg, "P01") is None
