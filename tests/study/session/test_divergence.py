"""A simulation that diverges mid-episode: one terminated episode is recorded, and the block goes on."""

from __future__ import annotations

import numpy as np

from coadapt_study.errors import SimulationDivergedError
from coadapt_study.loop.control_loop import ControlLoop
from coadapt_study.recording.readers import read_episodes, read_events, read_steps
from coadapt_study.study.session.run import SessionOptions, run_session
from coadapt_study.study.terminal import Terminal

DIVERGE_AT_TICK = 20  # agent ticks into the first episode


def test_a_diverged_episode_is_one_terminated_episode_and_the_block_continues(
    tmp_path, short_protocol, monkeypatch
) -> None:
    calls = {"n": 0}
    original = ControlLoop.substeps

    def diverging(self, n, stats=None):
        calls["n"] += 1
        if calls["n"] == DIVERGE_AT_TICK:
            raise SimulationDivergedError("joint 4 speed 31 rad/s > 20 rad/s (forced by the test)")
        return original(self, n, stats)

    monkeypatch.setattr(ControlLoop, "substeps", diverging)
    data = tmp_path / "participants"
    opts = SessionOptions(
        participant="P02", task=1, protocol_path=short_protocol, device="synthetic", data=data
    )
    result = run_session(opts, Terminal(echo=False))
    folder = data / "P02"
    eps = read_episodes(folder)
    human = eps[eps["phase"] == "human"].sort_values("episode")
    # episode 1 ended at the divergence; the block went on with full episodes
    assert human["episode"].tolist()[0] == 1 and len(human) >= 2
    assert human["steps"].tolist()[0] == DIVERGE_AT_TICK and not human["success"].iloc[0]
    assert (human["steps"].iloc[1:] == 50).all()
    first = read_steps(folder, 1, "human", 1)
    assert len(first) == DIVERGE_AT_TICK
    # one fragment: time never restarts (the diverged tick itself did not advance the forced plant)
    assert np.all(np.diff(first["t_s"].to_numpy()) >= 0) and first["t_s"].iloc[-1] > 0.3
    second = read_steps(folder, 1, "human", 2)
    assert second["t_s"].iloc[0] < 0.05 and len(second) == 50
    events = read_events(folder)
    diverged = [e for e in events if e["event"] == "episode_diverged"]
    assert len(diverged) == 1 and diverged[0]["episode"] == 1 and diverged[0]["steps"] == DIVERGE_AT_TICK
    assert result.blocks[0].test is not None  # the block finished and was scored
