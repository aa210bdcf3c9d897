"""Questionnaire answers: a pure function of the experience, the traits and the answer stream."""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest

from coadapt_study.human.synthetic import EpisodeExperience, answer, source_scores
from coadapt_study.protocol import load_protocol
from coadapt_study.protocol.synthetic import load_personas

EPISODE = EpisodeExperience(
    task=1, ticks=200, felt_ticks=100, late_rumble=0.4, dominance=0.3, own_input_n=30.0, start_n=25.0,
    best_n=35.0, end_rumble=0.5, end_input_n=30.0, end_dominance=0.3, let_go=False, judged_alone=False,
)  # fmt: skip
LATER = dataclasses.replace(EPISODE, felt_ticks=180, late_rumble=0.8, dominance=0.9)
UNFELT = dataclasses.replace(EPISODE, felt_ticks=0, late_rumble=0.0, best_n=None)


@pytest.fixture(scope="module")
def post():
    return load_protocol().study.post_questionnaire


@pytest.fixture(scope="module")
def mapping():
    return load_personas().questionnaire


def test_the_same_inputs_give_the_same_answers_and_nothing_is_changed(attentive, post, mapping):
    experience = [EPISODE, LATER]
    before = (copy.deepcopy(experience), attentive.model_dump(), post.model_dump(), mapping.model_dump())
    first = answer(experience, attentive.answers, np.random.default_rng(11), post, mapping)
    again = answer(experience, attentive.answers, np.random.default_rng(11), post, mapping)
    assert first == again
    assert before == (experience, attentive.model_dump(), post.model_dump(), mapping.model_dump())


def test_answers_depend_on_the_stream_only_through_its_state(attentive, post, mapping):
    rng = np.random.default_rng(12)
    first = answer([EPISODE], attentive.answers, rng, post, mapping)
    second = answer([EPISODE], attentive.answers, rng, post, mapping)  # the stream moved on
    assert answer([EPISODE], attentive.answers, np.random.default_rng(12), post, mapping) == first
    noisy = attentive.answers.likert_noise_sd > 0.0
    assert (first != second) == noisy or not noisy


def test_without_noise_bias_or_skips_a_likert_answer_is_the_scaled_score(attentive, post, mapping):
    quiet = attentive.answers.model_copy(
        update={"likert_noise_sd": 0.0, "likert_bias": 0.0, "skip_optional_prob": 0.0}
    )
    experience = [EPISODE, LATER]
    scores = source_scores(experience, quiet)
    out = answer(experience, quiet, np.random.default_rng(0), post, mapping)
    for item in post.items:
        if item.type == "likert":
            score = scores[mapping.sources.get(item.id, mapping.default_source)]
            score = mapping.unknown_score if score is None else score
            assert out[item.id] == min(max(round(1 + (item.scale - 1) * score), 1), item.scale), item.id


def test_rumble_sources_have_no_basis_when_nothing_was_felt(attentive):
    scores = source_scores([UNFELT, UNFELT], attentive.answers)
    assert scores["rumble_guidance"] is None and scores["perceived_success"] is None
    assert scores["improvement"] is None and scores["difficulty"] is None
    assert scores["control"] == pytest.approx(1.0 - UNFELT.dominance)


def test_source_scores_follow_the_experience(attentive):
    scores = source_scores([EPISODE, LATER], attentive.answers)
    assert scores["rumble_guidance"] == pytest.approx(280 / 400)
    assert scores["perceived_success"] == pytest.approx(0.6)
    assert scores["improvement"] == pytest.approx(0.9)  # 0.5 + (0.8 - 0.4)
    assert scores["trust"] == pytest.approx(0.6) and scores["control"] == pytest.approx(0.4)
    assert scores["joystick_experience"] == attentive.answers.joystick_experience
    assert source_scores([], attentive.answers)["control"] is None
