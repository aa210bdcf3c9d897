"""The synthetic participant behaves like a person in any regime: it presses harder when it sees no
contact, searches when no rumble is felt, and gets the force into the band wherever the physics allows.

The regimes span the earlier easy one (z reference 0.25 m up, 80 N: the untrained AI alone presses 45 N)
to the paper's (0.4375 m, 68 N: the untrained AI makes no contact) and one beyond, where even the AI's
untrained mean plus the human's full 100 N cannot reach the band. The AI is held at its untrained mean.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from coadapt_study.human.channel import HumanChannel
from coadapt_study.human.synthetic import SyntheticParticipant
from coadapt_study.learning.env import CoAdaptEnv
from coadapt_study.learning.human_seam import ScriptedForce
from coadapt_study.protocol import default_protocol_path, protocol_from_mapping
from coadapt_study.protocol.synthetic import load_personas

#: (z_offset_m, reference_force_n), from easy to the paper's regime and beyond it.
REGIMES = [(0.25, 80.0), (0.35, 70.0), (0.4375, 68.0), (0.46, 62.0)]
SEEDS = (0, 1, 2)
HUMAN_MAX_N = 100.0


def _regime(z_offset_m: float, reference_n: float):
    path = default_protocol_path()
    data = yaml.safe_load(Path(path).read_text())
    for task in ("task1", "task2", "task3"):
        data["tasks"][task] |= {"z_offset_m": z_offset_m, "reference_force_n": reference_n}
    return protocol_from_mapping(data, str(path), path.parent)


def _in_band(forces: list[float], protocol) -> bool:
    """Some 1-s running mean of the contact force is within the success band (±12 % of the reference)."""
    rate = int(protocol.learning.agent_rate_hz)
    ref = protocol.tasks.get(1).reference_force_n
    mean_1s = np.convolve(np.asarray(forces), np.ones(rate) / rate, "valid")
    return bool(np.any(np.abs(mean_1s - ref) <= protocol.learning.evaluation.success_threshold * ref))


def _episode(env: CoAdaptEnv, seed: int) -> tuple[list[float], list[float]]:
    """One Task-1 episode with the AI at its untrained mean; contact forces and human presses, N."""
    env.reset(seed=seed)
    forces, presses, done = [], [], False
    while not done:
        *_, term, trunc, info = env.step(np.zeros(env.actions.dim))
        forces.append(info["f_meas_n"])
        presses.append(info["f_human_n"])
        done = term or trunc
    return forces, presses


def _reachable(protocol) -> bool:
    """Some human press in 0..100 N, added to the untrained mean and held, puts the force in the band.

    The force grows with the press, so that is: 0 N does not overshoot the band and 100 N reaches it
    (each judged by the mean contact force over the episode's last second).
    """
    rate = int(protocol.learning.agent_rate_hz)
    ref = protocol.tasks.get(1).reference_force_n
    tol = protocol.learning.evaluation.success_threshold * ref
    last = {}
    for human_n in (0.0, HUMAN_MAX_N):
        env = CoAdaptEnv(1, protocol, ScriptedForce(lambda t, h=human_n: h))
        last[human_n] = float(np.mean(_episode(env, 0)[0][-rate:]))
    return last[0.0] <= ref + tol and last[HUMAN_MAX_N] >= ref - tol


def _session(protocol, seed: int, vibrotactile: bool = True, persona: str = "attentive"):
    """Up to the block's max episodes of Task 1: (first episode in the band or None, presses per episode)."""
    personas = load_personas()
    device = SyntheticParticipant(
        personas.personas[persona], 1.0 / protocol.learning.agent_rate_hz, seed=seed, persona=persona,
        questionnaire=personas.questionnaire,
    ).open()  # fmt: skip
    device.begin_task(1)
    channel = HumanChannel(
        device, protocol.human.feedback, vibrotactile, 1.0 / protocol.learning.agent_rate_hz
    )
    env = CoAdaptEnv(1, protocol, channel)
    max_episodes = protocol.study.blocks[0].max_episodes
    first, presses = None, []
    for episode in range(1, max_episodes + 1):
        forces, pressed = _episode(env, episode)
        presses.append(pressed)
        if first is None and _in_band(forces, protocol):
            first = episode
    return first, presses


@pytest.mark.parametrize(("z_offset_m", "reference_n"), REGIMES)
def test_an_attentive_vibrotactile_participant_reaches_the_band_wherever_the_physics_allows(
    z_offset_m, reference_n
):
    protocol = _regime(z_offset_m, reference_n)
    if _reachable(protocol):
        firsts = [_session(protocol, seed)[0] for seed in SEEDS]
        assert all(f is not None for f in firsts), (z_offset_m, reference_n, firsts)
    else:  # even 100 N cannot: it does not give up, it presses at (about) its maximum
        _, presses = _session(protocol, SEEDS[0])
        late = [float(np.mean(p[-50:])) for p in presses]
        assert np.mean(late[2:]) >= 0.9 * HUMAN_MAX_N, late


def test_the_family_spans_reachable_and_unreachable_regimes():
    reach = [_reachable(_regime(*r)) for r in REGIMES]
    assert reach[0] and reach[2] and not reach[-1], reach  # easy and the paper's: yes; beyond: no


def test_in_the_papers_regime_it_keeps_pressing_after_the_first_episode():
    """The old model pressed ~46 N in episode 1, then 0-9 N: it let go without a rumble, and never touched
    the surface again. A person who sees no contact presses harder."""
    protocol = _regime(0.4375, 68.0)
    for vibrotactile in (True, False):
        _, presses = _session(protocol, 0, vibrotactile)
        means = [float(np.mean(p)) for p in presses]
        assert min(means[1:]) > 40.0, (vibrotactile, means)  # ~40 N of its own press is needed to touch
