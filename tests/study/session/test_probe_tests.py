"""In silico probe tests: an autonomous test after every human episode, never trained on, never shown."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from coadapt_study.learning.env import CoAdaptEnv
from coadapt_study.ppo.algorithm import CoAdaptivePPO
from coadapt_study.ppo.evaluation import run_test_episode
from coadapt_study.protocol import load_protocol
from coadapt_study.recording.readers import read_episodes
from coadapt_study.study.block import BlockRunner
from coadapt_study.study.session.run import SessionOptions, run_session
from coadapt_study.study.terminal import Terminal
from coadapt_study.testing.protocols import write_scripted_device, write_short_protocol

#: columns that differ between two runs of the same session (wall-clock time)
CLOCK = ["duration_s", "started_at", "ended_at"]


def _session(root: Path, probe: bool, resume: bool = False) -> pd.DataFrame:
    protocol = write_short_protocol(root / "protocols", episodes=(3, 2, 2))
    device, answers = write_scripted_device(root / "device")
    opts = SessionOptions(
        participant="P05", task=1, protocol_path=protocol, device=device, data=root / "data",
        answers=answers, display=False, seed=3, probe_tests=probe, resume=resume,
    )  # fmt: skip
    run_session(opts, Terminal(echo=False))
    return read_episodes(root / "data" / "P05")


def _rows(episodes: pd.DataFrame, phase: str) -> pd.DataFrame:
    return episodes.loc[episodes["phase"] == phase].drop(columns=CLOCK).reset_index(drop=True)


def test_probes_follow_every_human_episode_but_the_last_and_change_nothing_else(tmp_path):
    with_probes = _session(tmp_path / "on", probe=True)
    without = _session(tmp_path / "off", probe=False)
    # training and the block's test are the same with or without probes (nothing trained on, no RNG used)
    pd.testing.assert_frame_equal(_rows(with_probes, "human"), _rows(without, "human"))
    pd.testing.assert_frame_equal(_rows(with_probes, "test"), _rows(without, "test"))
    assert (without["phase"] == "probe").sum() == 0
    probes = _rows(with_probes, "probe")
    assert list(probes["episode"]) == [1, 2]  # 3 human episodes; the last one's probe is the test itself
    assert (probes["f_human_mean_n"] == 0).all() and (probes["dominance"] == 1).all()  # the robot alone
    # each probe is the deterministic autonomous test of the checkpoint saved after that episode
    protocol = load_protocol(tmp_path / "on" / "protocols" / "short.yaml")
    folder = tmp_path / "on" / "data" / "P05"
    for row in probes.itertuples(index=False):
        model = CoAdaptivePPO.load(folder / "models" / f"task1_ep{row.episode:03d}.zip", device="cpu")
        again = run_test_episode(
            model, CoAdaptEnv(1, protocol), protocol.learning.evaluation.success_threshold
        )
        assert again.mae_n == pytest.approx(row.force_mae_n, rel=1e-12)
        assert (folder / "steps" / f"task1_probe_ep{row.episode:03d}.parquet").is_file()


def test_a_probe_lost_in_a_crash_is_run_on_resume(tmp_path, monkeypatch):
    reference = _session(tmp_path / "ref", probe=True)
    original = BlockRunner._record_test
    calls = {"probe": 0}

    def crash_at_first_probe(self, trainer, phase, episode):
        if phase == "probe" and calls["probe"] == 0:
            calls["probe"] += 1
            raise KeyboardInterrupt  # the session stops after episode 1's row, before its probe
        return original(self, trainer, phase, episode)

    monkeypatch.setattr(BlockRunner, "_record_test", crash_at_first_probe)
    with pytest.raises(KeyboardInterrupt):
        _session(tmp_path / "crash", probe=True)
    partial = read_episodes(tmp_path / "crash" / "data" / "P05")
    assert list(partial["phase"]) == ["human"]
    resumed = _session(tmp_path / "crash", probe=True, resume=True)
    keep = [c for c in reference.columns if c not in CLOCK and c != "session"]
    for phase in ("human", "probe", "test"):
        pd.testing.assert_frame_equal(_rows(resumed, phase)[keep], _rows(reference, phase)[keep])
