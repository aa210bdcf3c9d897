"""The synthetic participant, personas and cohorts: behaviour from what it perceives, nothing more."""

from __future__ import annotations

import dataclasses
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from coadapt_study.errors import DeviceError, ProtocolError
from coadapt_study.human.channel import DisplayPercept, HumanChannel
from coadapt_study.human.device_registry import open_device
from coadapt_study.human.personas import sample_cohort
from coadapt_study.human.synthetic import SyntheticParticipant
from coadapt_study.learning.env import CoAdaptEnv
from coadapt_study.protocol import load_protocol
from coadapt_study.protocol.loader import shipped_protocol
from coadapt_study.protocol.synthetic import PersonaParams, PersonaSet, default_personas_path, load_personas
from coadapt_study.study.questionnaire import answer_from_mapping

DT = 0.02  # agent tick, s
#: The AI's constant action in Task 1: the untrained policy's mean, ~150 N press at mid z stiffness (100),
#: leaving ~35 N to the human (the stiffness pulls the tool up by ~105 N).
AI_ACTION = np.array([0.0, 0.0])
SEEDS = (0, 1, 2)
BAND_EPISODES_RUMBLE = 3  # the rumble condition must reach the band within this many episodes
VISUAL_EPISODES = 8  # episodes given to the visual-only condition
NEVER = VISUAL_EPISODES + 1


@pytest.fixture(scope="module")
def personas() -> PersonaSet:
    return load_personas()


def participant(personas: PersonaSet, name: str = "attentive", seed: int = 0, **updates: Any):
    params = personas.personas[name]
    for section, values in updates.items():
        params = params.model_copy(update={section: getattr(params, section).model_copy(update=values)})
    return SyntheticParticipant(
        params, DT, seed=seed, persona=name, questionnaire=personas.questionnaire
    ).open()


# -- a toy plant (no physics): fast checks of the participant's logic -----------------------------------
PULL_N = 105.0  # the z stiffness pulls the tool up with ~105 N in Task 1 (mid stiffness)
REF_N = 80.0
AI_N = 150.0  # the untrained policy's mean press: the human must add ~35 N


def toy_episode(
    channel: HumanChannel, ai_n: float, ticks: int = 200, perturb: Callable[[dict], None] | None = None
) -> list[float]:
    """One episode against ``f_meas = ai + human - pull`` (the unit delay included); the presses, N."""
    channel.reset()
    human, forces = 0.0, []
    for k in range(ticks):
        f_meas = max(0.0, ai_n + human - PULL_N)
        info = {
            "t_s": (k + 1) * DT, "step": k, "f_ai_n": ai_n, "f_human_n": human, "contact": True,
            "force_error_n": REF_N - f_meas, "f_meas_n": f_meas, "f_ref_n": REF_N,
        }  # fmt: skip
        if perturb is not None:
            perturb(info)
        human = channel.after_step(info)
        forces.append(human)
    return forces


def toy_channel(device: SyntheticParticipant, vibrotactile: bool = True) -> HumanChannel:
    return HumanChannel(device, shipped_protocol().human.feedback, vibrotactile, DT)


# -- it perceives only rumble and display ---------------------------------------------------------------
def test_participant_gets_the_rumble_and_the_display_percept_never_the_force_error() -> None:
    assert not any("error" in f.name for f in dataclasses.fields(DisplayPercept))
    public = {n for n in dir(SyntheticParticipant) if not n.startswith("_")}
    inputs = {"send_feedback", "observe", "new_episode", "begin_task", "read", "answer"}
    assert inputs <= public
    assert not any("error" in n or "info" in n for n in public)


def test_flipping_the_force_error_sign_at_equal_rumble_does_not_change_its_presses(personas) -> None:
    rng = np.random.default_rng(5)

    def scramble(info: dict) -> None:
        info["force_error_n"] = -info["force_error_n"]  # eq. 13 is symmetric: same rumble
        info["f_meas_n"] = float(rng.uniform(0, 200))
        info["f_ref_n"] = float(rng.uniform(0, 200))

    plain = toy_channel(participant(personas, seed=3))
    scrambled = toy_channel(participant(personas, seed=3))
    for _ in range(2):
        assert toy_episode(plain, AI_N) == toy_episode(scrambled, AI_N, perturb=scramble)


def test_shuffled_force_error_without_rumble_does_not_change_its_presses(personas) -> None:
    rng = np.random.default_rng(6)

    def shuffle(info: dict) -> None:
        info["force_error_n"] = float(rng.uniform(-80, 80))

    plain = toy_channel(participant(personas, seed=4), vibrotactile=False)
    shuffled = toy_channel(participant(personas, seed=4), vibrotactile=False)
    for _ in range(2):
        assert toy_episode(plain, AI_N) == toy_episode(shuffled, AI_N, perturb=shuffle)


def test_same_seed_same_presses_other_seed_other_presses(personas) -> None:
    a = toy_episode(toy_channel(participant(personas, seed=1)), AI_N)
    b = toy_episode(toy_channel(participant(personas, seed=1)), AI_N)
    c = toy_episode(toy_channel(participant(personas, seed=2)), AI_N)
    assert a == b and a != c
    assert all(0.0 <= f <= 100.0 for f in a)


def test_presses_stay_in_range_and_respect_the_slew_limit(personas) -> None:
    device = participant(personas, "erratic", seed=0, motor={"noise_sd_n": 0.0, "drift_sd_n": 0.0})
    forces = toy_episode(toy_channel(device), AI_N)
    steps = np.abs(np.diff([0.0, *forces]))
    assert steps.max() <= device.params.motor.slew_limit_n_per_s * DT + 1e-9
    assert min(forces) >= 0.0 and max(forces) <= 100.0


# -- within and across episodes --------------------------------------------------------------------------
def test_without_any_rumble_it_stops_sweeping_and_holds_a_guess(personas) -> None:
    channel = toy_channel(participant(personas, seed=0), vibrotactile=False)
    first = toy_episode(channel, AI_N)
    later = [toy_episode(channel, AI_N) for _ in range(3)]
    assert max(first) - min(first[20:]) > 40.0  # searched for a vibration that never came
    for episode in later:
        assert np.std(episode[30:]) < 3.0  # then holds its guess (motor noise only)


@pytest.mark.parametrize("fade", [0.0, 0.2])
def test_it_starts_next_episode_near_the_input_that_made_the_rumble_strongest(personas, fade: float) -> None:
    """... less the hand-over fade (it tries a little less each episode from ``handover.from_episode``)."""
    device = participant(personas, seed=0, handover={"from_episode": 2, "fade_fraction": fade})
    channel = toy_channel(device)
    toy_episode(channel, AI_N)
    device.end_episode()
    remembered = device.remembered_input_n()
    assert remembered == pytest.approx(REF_N + PULL_N - AI_N, abs=4.0)
    forces = toy_episode(channel, AI_N)
    device.end_episode()
    start = remembered * (1.0 - fade)
    assert device.experience[1].start_n == pytest.approx(start)
    assert np.mean(forces[12:22]) == pytest.approx(start, abs=3.0)  # arrived, not yet judging


def test_it_eases_off_as_the_robots_press_grows(personas) -> None:
    """Robot press +6 N per episode: easing (read off the dominance gauge) starts it nearer the need."""
    starts: dict[float, list[float]] = {}
    for gain in (1.0, 0.0):
        device = participant(
            personas, seed=2, learning={"easing_gain": gain}, handover={"fade_fraction": 0.0}
        )
        channel = toy_channel(device)
        for k in range(6):
            toy_episode(channel, AI_N - 10.0 + 6.0 * k)
        device.end_episode()
        starts[gain] = [e.start_n for e in device.experience[2:]]
    needs = [REF_N + PULL_N - (AI_N - 10.0 + 6.0 * k) for k in range(2, 6)]
    error = {g: np.mean(np.abs(np.subtract(s, needs))) for g, s in starts.items()}
    assert error[1.0] < error[0.0] - 2.0


def _episodes_until_end_early(channel: HumanChannel, ai_n: Callable[[int], float], limit: int) -> int | None:
    """Episodes (1-based) until it pressed "end early", read like the block runner does (the channel's
    events after each episode, no polls in between); None if it never did within ``limit``."""
    for episode in range(1, limit + 1):
        toy_episode(channel, ai_n(episode))
        if channel.consume_events().end_early:
            return episode
    return None


def test_it_ends_early_when_its_input_became_small_and_the_rumble_stays_strong(personas) -> None:
    """The robot supplies all the force: letting go keeps the rumble strong -> end early, not too soon."""
    device = participant(personas, seed=0)
    ee = device.params.end_early
    ended = _episodes_until_end_early(toy_channel(device), lambda _: REF_N + PULL_N, 8)
    assert ended is not None and ee.min_episodes <= ended <= ee.min_episodes + 1
    device.end_episode()
    judged = device.experience[-ee.rumble_episodes :]
    assert all(e.judged_alone and e.let_go for e in judged)
    peak = max(e.best_n or 0.0 for e in device.experience)
    assert all(e.end_input_n <= ee.small_input_fraction * max(peak, 1.0) for e in judged)
    assert all(e.end_rumble >= 0.8 for e in judged)  # the rumble at the end: near the target


def test_it_does_not_end_early_while_its_input_is_still_needed(personas) -> None:
    """The robot presses ~150 N: the participant's ~35 N is needed; letting go weakens the rumble."""
    device = participant(personas, seed=0)
    assert _episodes_until_end_early(toy_channel(device), lambda _: AI_N, 8) is None
    device.end_episode()
    assert not any(e.let_go or e.judged_alone for e in device.experience)
    assert np.mean([e.own_input_n for e in device.experience[1:]]) > 20.0


def test_it_ends_early_only_after_the_robot_has_taken_over(personas) -> None:
    """The robot's press grows 7 N per episode (the need falls from 35 N to 0 by episode 6): it ends once
    the robot leaves it at most a small fraction of its first input, not before."""
    for seed in SEEDS:
        device = participant(personas, seed=seed)
        ended = _episodes_until_end_early(toy_channel(device), lambda k: min(AI_N + 7.0 * (k - 1), 185.0), 10)
        assert ended is not None and ended >= 5, (seed, ended)  # episode 5: the robot leaves 7 N
        device.end_episode()
        first = device.experience[0].own_input_n
        assert device.experience[-1].end_input_n <= device.params.end_early.small_input_fraction * first


def test_without_rumble_it_ends_early_when_the_gauge_has_plateaued_high(personas) -> None:
    """Visual only: the robot's press rises 12 N per episode up to all the force; the participant eases
    off by what it reads off the gauge, and ends once the dominance is high and no longer rising."""
    device = participant(personas, seed=1)
    ee = device.params.end_early
    ended = _episodes_until_end_early(
        toy_channel(device, vibrotactile=False), lambda k: min(AI_N + 12.0 * (k - 1), 185.0), 10
    )
    assert ended is not None and ended >= ee.min_episodes
    device.end_episode()
    judged = device.experience[-ee.plateau_episodes :]
    assert all(e.judged_alone and e.end_dominance >= ee.plateau_dominance for e in judged)
    assert all(e.felt_ticks == 0 for e in device.experience)


def test_without_rumble_it_does_not_end_early_while_the_gauge_still_rises_or_stays_low(personas) -> None:
    still = participant(personas, seed=1)
    assert _episodes_until_end_early(toy_channel(still, vibrotactile=False), lambda _: AI_N, 8) is None
    rising = participant(personas, seed=1, end_early={"plateau_rise": 0.0})  # any rise counts as rising
    assert (
        _episodes_until_end_early(toy_channel(rising, vibrotactile=False), lambda k: AI_N + 12.0 * (k - 1), 8)
        is None
    )


def test_a_poll_between_episodes_finds_the_stick_released_and_confirm_pressed(personas) -> None:
    device = participant(personas, seed=0)
    first = device.read()  # "press X to start" before the first episode
    assert first.confirm and first.force_n == 0.0
    forces = toy_episode(toy_channel(device), AI_N)
    assert max(forces) > 20.0
    poll = device.read()
    assert poll.confirm and poll.force_n == 0.0 and len(device.experience) == 1


def test_a_pickled_participant_continues_identically(personas) -> None:
    import pickle

    device = participant(personas, seed=5)
    toy_episode(toy_channel(device), AI_N)
    copy = pickle.loads(pickle.dumps(device)).open()  # a pickled device comes back closed
    assert toy_episode(toy_channel(device), AI_N) == toy_episode(toy_channel(copy), AI_N)


def test_a_pickled_open_device_comes_back_closed_and_reopens(personas) -> None:
    import pickle

    device = participant(personas, seed=5).open()
    copy = pickle.loads(pickle.dumps(device))
    assert device.is_open and not copy.is_open
    with pytest.raises(DeviceError):
        copy.read()
    assert copy.open().is_open


# -- the behaviour test: Task 1, fixed AI action, rumble vs visual only -------------------------
def _episodes_to_band(env: CoAdaptEnv, device: SyntheticParticipant, vibrotactile: bool, limit: int) -> int:
    """First episode (1-based) whose force MAE is within the success band; ``limit + 1`` if none."""
    band = env.protocol.learning.evaluation.success_threshold  # 0.12
    env.set_human(HumanChannel(device, env.protocol.human.feedback, vibrotactile, env.tick_s))
    try:
        for episode in range(1, limit + 1):
            env.reset(seed=episode)
            errors, refs, done = [], [], False
            while not done:
                _, _, terminated, truncated, info = env.step(AI_ACTION)
                errors.append(abs(info["f_meas_n"] - info["f_ref_n"]))
                refs.append(info["f_ref_n"])
                done = terminated or truncated
            if np.mean(errors) <= band * np.mean(refs):
                return episode
    finally:
        env.set_human(None)
    return limit + 1


def test_rumble_brings_an_attentive_participant_into_the_band_faster_than_visual_only(
    personas, easy_protocol
) -> None:
    """Each seed separately (not the mean): the claim is about every participant, and a mean would hide a
    seed where visual-only wins; visual-only can only land in the band by chance (no error signal).

    In the easy regime (coadaptation-easy.yaml), where a whole episode can be in the band with the AI held
    at its untrained mean; in the paper's regime that needs 100 N from the first tick (see
    test_synthetic_regimes.py for the paper's regime and the family between)."""
    env = CoAdaptEnv(task=1, protocol=easy_protocol)
    result = {}
    for seed in SEEDS:
        rumble = _episodes_to_band(env, participant(personas, seed=seed), True, BAND_EPISODES_RUMBLE)
        visual = _episodes_to_band(env, participant(personas, seed=seed), False, VISUAL_EPISODES)
        result[seed] = (rumble, visual)
    env.close()
    assert all(r <= BAND_EPISODES_RUMBLE for r, _ in result.values()), result
    assert all(v > r for r, v in result.values()), result
    assert np.mean([v for _, v in result.values()]) - np.mean([r for r, _ in result.values()]) >= 3, result


# -- factory ---------------------------------------------------------------------------------------------
def test_synthetic_spec_opens_the_default_persona_and_a_named_one() -> None:
    with open_device("synthetic", shipped_protocol().human.device, tick_s=DT) as device:
        assert isinstance(device, SyntheticParticipant) and device.persona == "attentive"
    with open_device("synthetic:erratic", shipped_protocol().human.device, tick_s=DT) as device:
        assert device.persona == "erratic" and device.params == load_personas().personas["erratic"]
    with open_device("synthetic:average:7", shipped_protocol().human.device, tick_s=DT) as device:
        assert device.seed == 7


def test_unknown_persona_is_one_line_naming_it_and_the_valid_ones() -> None:
    with pytest.raises(DeviceError) as info:
        open_device("synthetic:sleepy", shipped_protocol().human.device, tick_s=DT)
    message = str(info.value)
    assert "'sleepy'" in message and all(n in message for n in ("attentive", "average", "erratic"))
    assert "\n" not in message


def test_synthetic_spec_needs_the_tick_period() -> None:
    with pytest.raises(DeviceError, match="tick_s"):
        open_device("synthetic", shipped_protocol().human.device)


# -- personas and cohorts --------------------------------------------------------------------------------
def test_shipped_personas_load_and_validate(personas) -> None:
    assert {"attentive", "average", "erratic"} <= set(personas.personas)
    assert personas.default == "attentive"
    for p in personas.personas.values():
        assert 0.15 <= p.reaction_delay_s.low_s <= p.reaction_delay_s.high_s <= 0.30
    # no hidden defaults: the file spells out every field of every persona
    raw = yaml.safe_load(default_personas_path().read_text(encoding="utf-8"))
    for name in personas.personas:
        assert set(raw["personas"][name]) == set(PersonaParams.model_fields)


def _write_personas(tmp_path: Path, edit: Callable[[dict], None]) -> Path:
    data = yaml.safe_load(default_personas_path().read_text(encoding="utf-8"))
    edit(data)
    path = tmp_path / "personas.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def test_a_bad_persona_value_is_refused_naming_file_field_and_value(tmp_path: Path) -> None:
    path = _write_personas(tmp_path, lambda d: d["personas"]["attentive"]["motor"].update(noise_sd_n=-2.5))
    with pytest.raises(ProtocolError) as info:
        load_personas(path)
    message = str(info.value)
    assert str(path) in message and "personas.attentive.motor.noise_sd_n" in message and "-2.5" in message


@pytest.mark.parametrize(
    ("edit", "expected"),
    [
        (lambda d: d["personas"]["average"]["search"].update(sweep_speed=3), "sweep_speed"),
        (lambda d: d["cohort_weights"].update(sleepy=1.0), "sleepy"),
        (lambda d: d.update(default="sleepy"), "sleepy"),
        (lambda d: d["personas"]["erratic"]["reaction_delay_s"].update(low_s=0.5), "high_s"),
        (lambda d: d["questionnaire"]["sources"].update(task_difficulty="mood"), "task_difficulty"),
    ],
)
def test_invalid_persona_files_are_refused(tmp_path: Path, edit, expected: str) -> None:
    with pytest.raises(ProtocolError, match=expected):
        load_personas(_write_personas(tmp_path, edit))


def test_cohort_is_deterministic_for_a_seed_and_stable_in_size(personas) -> None:
    a = sample_cohort(12, seed=3, personas=personas)
    assert a == sample_cohort(12, seed=3, personas=personas)
    assert a[:5] == sample_cohort(5, seed=3, personas=personas)
    assert a != sample_cohort(12, seed=4, personas=personas)
    assert [d.index for d in a] == list(range(12))
    assert len({d.seed for d in a}) == 12


def test_cohort_follows_the_configured_weights_roughly(personas) -> None:
    n = 600
    counts = Counter(d.persona for d in sample_cohort(n, seed=0, personas=personas))
    total = sum(personas.cohort_weights.values())
    for name, weight in personas.cohort_weights.items():
        assert counts[name] / n == pytest.approx(weight / total, abs=0.06)


def test_cohort_jitter_varies_parameters_within_their_bounds(personas) -> None:
    draws = sample_cohort(40, seed=1, personas=personas)
    attentive = [d for d in draws if d.persona == "attentive"]
    assert len({d.params.motor.noise_sd_n for d in attentive}) == len(attentive)
    base = personas.personas["attentive"].motor.noise_sd_n
    assert np.mean([d.params.motor.noise_sd_n for d in attentive]) == pytest.approx(base, rel=0.2)
    for d in draws:
        PersonaParams.model_validate(d.params.model_dump())  # still valid
    still = personas.model_copy(update={"jitter": personas.jitter.model_copy(update={"relative_sd": 0.0})})
    assert all(d.params == personas.personas[d.persona] for d in sample_cohort(10, 1, still))


# -- questionnaires --------------------------------------------------------------------------------------
def _session(personas: PersonaSet, vibrotactile: bool, ai_n: list[float], **updates: Any):
    device = participant(personas, seed=0, **updates)
    channel = toy_channel(device, vibrotactile)
    for a in ai_n:
        toy_episode(channel, a)
    return device


def test_answers_are_valid_for_the_studys_questionnaires(personas) -> None:
    study = load_protocol().study
    for name in personas.personas:
        for seed in SEEDS:
            device = participant(personas, name, seed=seed)
            pre = device.answer(study.pre_questionnaire)
            answer_from_mapping(study.pre_questionnaire, pre)  # raises on an invalid value
            channel = toy_channel(device)
            toy_episode(channel, AI_N)
            post = device.answer(study.post_questionnaire)
            answer_from_mapping(study.post_questionnaire, post)
            assert set(post) == set(study.post_questionnaire.item_ids)
            for item in study.post_questionnaire.items:
                if not item.optional:
                    assert post[item.id] is not None


def test_vibration_answers_follow_the_rumble_it_felt_and_are_neutral_without_it(personas) -> None:
    post = load_protocol().study.post_questionnaire
    calm = {"answers": {"likert_noise_sd": 0.0, "likert_bias": 0.0}}
    felt = _session(personas, True, [AI_N] * 3, **calm).answer(post)
    none = _session(personas, False, [AI_N] * 3, **calm).answer(post)
    for item in ("vibration_helpful", "vibration_engaging", "adapted_to_vibration"):
        assert none[item] == 3  # never felt any rumble: no basis, neutral
        assert felt[item] >= 4
    assert felt["vibration_helpful"] > none["vibration_helpful"]


def test_feeling_in_control_falls_as_the_robot_took_over(personas) -> None:
    post = load_protocol().study.post_questionnaire
    calm = {"answers": {"likert_noise_sd": 0.0, "likert_bias": 0.0}}
    human_heavy = _session(personas, True, [AI_N - 20.0] * 4, **calm).answer(post)
    robot_heavy = _session(
        personas, True, [AI_N - 20.0, AI_N + 10.0, AI_N + 40.0, AI_N + 40.0], **calm
    ).answer(post)
    assert robot_heavy["in_control_most_time"] < human_heavy["in_control_most_time"]
    assert robot_heavy["trusted_robot"] > human_heavy["trusted_robot"]


def test_pre_questionnaire_reflects_prior_experience_traits(personas) -> None:
    pre = load_protocol().study.pre_questionnaire
    calm = {"answers": {"likert_noise_sd": 0.0, "likert_bias": 0.0}}
    gamer = participant(personas, "attentive", **calm).answer(pre)
    novice = participant(personas, "erratic", **calm).answer(pre)
    assert gamer["prior_joystick_use"] > novice["prior_joystick_use"]
