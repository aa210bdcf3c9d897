"""The façade composes the parts: no attribute is made outside ``__init__``; the parts' streams."""

from __future__ import annotations

import ast
import zlib
from pathlib import Path

import numpy as np
import pytest

import coadapt_study.human.synthetic as package
from coadapt_study.errors import DeviceError
from coadapt_study.human.channel import DisplayPercept
from coadapt_study.human.devices.base import restore_device, snapshot_classes
from coadapt_study.human.synthetic import SyntheticParticipant, answer, make_synthetic_device
from coadapt_study.human.synthetic.participant import answer_stream
from coadapt_study.protocol import load_protocol
from coadapt_study.protocol.synthetic import load_personas
from coadapt_study.recording.state_codec import class_table, decode_state, encode_state
from tests.human.synthetic.conftest import TICK_S

PACKAGE_DIR = Path(package.__file__).parent


def _attributes_made_outside_init(tree: ast.Module) -> list[str]:
    """``self.X = ...`` in a method where X is neither assigned in that class's ``__init__`` nor a field."""
    found = []
    for cls in (n for n in ast.walk(tree) if isinstance(n, ast.ClassDef)):
        methods = [n for n in cls.body if isinstance(n, ast.FunctionDef)]

        def assigned(fn: ast.FunctionDef) -> set[str]:
            names = set()
            for node in ast.walk(fn):
                targets = node.targets if isinstance(node, ast.Assign) else []
                if isinstance(node, (ast.AnnAssign, ast.AugAssign)):
                    targets = [node.target]
                for t in targets:
                    for sub in ast.walk(t):
                        if (
                            isinstance(sub, ast.Attribute)
                            and isinstance(sub.value, ast.Name)
                            and sub.value.id == "self"
                        ):
                            names.add(sub.attr)
            return names

        init = next((m for m in methods if m.name == "__init__"), None)
        known = assigned(init) if init is not None else set()
        # a dataclass's fields are made by its generated __init__
        known |= {
            n.target.id for n in cls.body if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name)
        }
        for m in methods:
            if m.name != "__init__":
                found += [f"{cls.name}.{m.name}: self.{a}" for a in sorted(assigned(m) - known)]
    return found


def test_no_attribute_of_any_part_is_made_outside_init():
    offenders = []
    for path in sorted(PACKAGE_DIR.glob("*.py")):
        offenders += [f"{path.name}: {o}" for o in _attributes_made_outside_init(ast.parse(path.read_text()))]
    assert offenders == []


def test_the_check_finds_an_attribute_made_outside_init():
    code = (
        "class A:\n    z: int\n    def __init__(self):\n        self.x = 1\n"
        "    def f(self):\n        self.y = self.z = 2\n"
    )
    assert _attributes_made_outside_init(ast.parse(code)) == ["A.f: self.y"]


def _tick(p: SyntheticParticipant, i: int, rumble: float) -> float:
    p.send_feedback(rumble)
    p.observe(DisplayPercept(contact=True, human_force_n=30.0, dominance=0.4, t_s=i * TICK_S, step=i))
    return p.read().force_n


def test_each_episode_gets_a_fresh_search_and_the_hand_starts_released():
    params = load_personas().persona("attentive")
    p = SyntheticParticipant(params, TICK_S, seed=3).open()
    p.new_episode()
    first = p._search
    forces = [_tick(p, i, 0.3) for i in range(100)]
    p.new_episode()
    assert p._search is not first and p._search.ticks == 0 and p._motor.u == 0.0
    assert max(forces) > 20.0 and len(p.experience) == 1


def test_answering_never_changes_a_press_and_uses_the_answer_stream_alone():
    params = load_personas().persona("attentive")
    post = load_protocol().study.post_questionnaire
    a, b = (SyntheticParticipant(params, TICK_S, seed=5).open() for _ in range(2))
    a.answer(post)  # a answers a questionnaire first, b does not
    assert [_tick(a, i, 0.2) for i in range(150)] == [_tick(b, i, 0.2) for i in range(150)]
    stream = np.random.default_rng(np.random.SeedSequence(5, spawn_key=(2, zlib.crc32(post.id.encode()))))
    mapping = load_personas().questionnaire
    b.end_episode()
    assert b.answer(post) == answer(b.experience, params.answers, stream, post, mapping)


def test_a_questionnaires_answers_do_not_depend_on_the_questionnaires_answered_before_it():
    """What makes a resumed session answer as the uninterrupted one: answering ``pre`` (recorded before an
    interruption, not answered again after it) leaves the answers to ``post`` as they are, and answering
    ``post`` again from the same state gives the same answers."""
    params = load_personas().persona("average")
    study = load_protocol().study
    a, b = (SyntheticParticipant(params, TICK_S, seed=8).open() for _ in range(2))
    a.answer(study.pre_questionnaire)
    for p in (a, b):
        p.new_episode()
        for i in range(120):
            _tick(p, i, 0.4)
    answers = a.answer(study.post_questionnaire)
    assert answers == b.answer(study.post_questionnaire) == a.answer(study.post_questionnaire)
    pre, post = study.pre_questionnaire.id, study.post_questionnaire.id
    assert answer_stream(8, pre).random() != answer_stream(8, post).random()


def test_a_participant_saved_mid_episode_continues_with_the_same_presses():
    params = load_personas().persona("average")
    p = SyntheticParticipant(params, TICK_S, seed=9).open()
    p.new_episode()
    for i in range(60):
        _tick(p, i, 0.1 + 0.001 * i)
    classes = class_table(snapshot_classes())
    copy = restore_device(decode_state(encode_state(p.snapshot(), classes), "s", classes)).open()
    assert copy._search.memory is copy._memories.get(1)  # the parts still share one memory and stream
    assert copy._search.rng is copy._rng
    rest = [_tick(p, i, 0.3) for i in range(60, 200)]
    assert [_tick(copy, i, 0.3) for i in range(60, 200)] == rest


@pytest.mark.parametrize("arg", [":", "attentive:", ":3", " : "])
def test_a_spec_with_an_empty_persona_or_seed_is_refused_not_defaulted(arg: str) -> None:
    cfg = load_protocol().human.device
    with pytest.raises(DeviceError, match=r"'synthetic:.*expected synthetic\[:PERSONA\[:SEED\]\]"):
        make_synthetic_device(arg, cfg, TICK_S)
    assert make_synthetic_device("", cfg, TICK_S).seed == 0  # plain `synthetic`: the default persona, seed 0
