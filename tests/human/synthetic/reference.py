"""Reference traces of the synthetic participant: record them in closed loop, replay them open loop.

A participant's output (press force, confirm and end-early buttons per read, questionnaire answers) is a
function of its parameters, its seed and the sequence of calls made on it (rumble sent, display observed,
reads, episode and task boundaries). :func:`record_case` runs it in closed loop with the real env
(:class:`~coadapt_study.learning.env.CoAdaptEnv` + :class:`~coadapt_study.human.channel.HumanChannel`,
the AI drawing seeded Gaussian actions like an untrained policy's exploration), and logs every call with
its arguments and every result. :func:`replay` makes the same calls on a fresh participant and returns
what it produced, so a stored log checks a participant exactly (``==`` on float64) without running MuJoCo.

The stored reference ``data/synthetic_reference.npz`` was recorded from the single-class
``coadapt_study/human/synthetic.py`` of commit fbf0a63 (before it was split into parts); the cases
(personas, protocols, conditions, seeds, tasks) are :data:`CASES`. Its questionnaire answers are those of
one answer stream per questionnaire, keyed by (seed, questionnaire id)
(:func:`~coadapt_study.human.synthetic.participant.answer_stream`), replayed on the recorded calls; the
press forces, buttons, experience and scores are the commit's. Regenerate it (only when the model's
behaviour is meant to change) with ``PYTHONPATH=$PWD python -m tests.human.synthetic.reference``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from coadapt_study.human.channel import DisplayPercept, HumanChannel
from coadapt_study.human.devices.base import HumanCommand, HumanDevice
from coadapt_study.human.synthetic import SyntheticParticipant
from coadapt_study.protocol import load_protocol
from coadapt_study.protocol.loader import repo_protocols_dir
from coadapt_study.protocol.study import Questionnaire
from coadapt_study.protocol.synthetic import PersonaParams, QuestionnaireMapping, load_personas

REFERENCE_PATH = Path(__file__).parent / "data" / "synthetic_reference.npz"

# Event kinds of a call log (``kinds``); ``args`` rows hold each call's arguments (unused columns 0).
BEGIN_TASK, NEW_EPISODE, OBSERVE, FEEDBACK, READ, END_EPISODE, ANSWER = range(7)
#: Columns of an ``args`` row: OBSERVE (contact, human_force_n, dominance, t_s, step), FEEDBACK
#: (intensity), BEGIN_TASK (task), ANSWER (questionnaire index).
N_ARGS = 5


@dataclass(frozen=True, slots=True)
class Case:
    """One recorded run: a persona in a protocol's regime and condition, a seed, the tasks it does."""

    persona: str
    protocol: str  # file in protocols/
    vibrotactile: bool
    seed: int
    tasks: tuple[int, ...]
    episodes: int  # at most this many episodes per task (fewer if it ends early)


#: The stored cases (< 200 kB): every persona; the paper's and the easy regime; both conditions; several
#: seeds; Tasks 1 and 2 (its memory is per task); ending early by the rumble rule and by the gauge's.
CASES = (
    Case("attentive", "coadaptation-easy.yaml", True, 1, (1, 2), 8),
    Case("average", "coadaptation.yaml", False, 0, (1,), 5),
    Case("erratic", "coadaptation-easy.yaml", False, 2, (1,), 8),
    Case("erratic", "coadaptation.yaml", True, 0, (1,), 5),
)


class CallLog(HumanDevice):
    """A device that forwards every call to a participant and logs the call and its result."""

    def __init__(self, inner: SyntheticParticipant) -> None:
        super().__init__()
        self.inner = inner
        self.kinds: list[int] = []
        self.args: list[list[float]] = []
        self.forces: list[float] = []
        self.buttons: list[tuple[bool, bool]] = []

    @property
    def name(self) -> str:
        return f"log of {self.inner.name}"

    def log(self, kind: int, *args: float) -> None:
        self.kinds.append(kind)
        self.args.append([float(a) for a in args] + [0.0] * (N_ARGS - len(args)))

    def _open(self) -> None:
        self.inner.open()

    def _close(self) -> None:
        self.inner.close()

    def _send_feedback(self, intensity: float) -> None:
        self.log(FEEDBACK, intensity)
        self.inner.send_feedback(intensity)

    def _read(self) -> HumanCommand:
        self.log(READ)
        cmd = self.inner.read()
        self.forces.append(cmd.force_n)
        self.buttons.append((cmd.confirm, cmd.end_early))
        return cmd

    def observe(self, percept: DisplayPercept) -> None:
        self.log(
            OBSERVE, percept.contact, percept.human_force_n, percept.dominance, percept.t_s, percept.step
        )
        self.inner.observe(percept)

    def new_episode(self) -> None:
        self.log(NEW_EPISODE)
        self.inner.new_episode()

    def end_episode(self) -> None:
        self.log(END_EPISODE)
        self.inner.end_episode()

    def begin_task(self, task: int) -> None:
        self.log(BEGIN_TASK, task)
        self.inner.begin_task(task)


def _participant(params: PersonaParams, tick_s: float, seed: int, mapping: QuestionnaireMapping):
    return SyntheticParticipant(params, tick_s, seed=seed, persona="reference", questionnaire=mapping)


#: sd of the AI's exploration around its mean action (normalised units), like an untrained policy's.
EXPLORATION_SD = 0.15

#: The AI's mean action moves linearly from the untrained mean (0) to :data:`CONVERGED` over this many
#: episodes of a task (then stays there), so the participant has something to hand over.
AIM_EPISODES = 3

#: The AI's action after "learning" (press N, z stiffness 1/s^2) per regime: the paper's converged PPO-only
#: Task-1 action (182.98 N, 62.04; protocols/coadaptation.yaml's comment: ~68 N contact), and for the easy
#: regime (contact ~ press - 1.05 k_z) the press giving its 80 N at the untrained k_z of 100.
CONVERGED = {"coadaptation.yaml": (182.98, 62.04), "coadaptation-easy.yaml": (185.0, 100.0)}


def _converged_action(env: Any, protocol_file: str) -> np.ndarray:
    """The normalised action the AI moves to over the episodes (zeros elsewhere: the untrained mean)."""
    press_n, k_z = CONVERGED[protocol_file]
    k = env.protocol.learning.actions.stiffness_z
    aim = np.zeros(env.actions.dim)
    aim[env.actions.press_index] = env.actions.normalised_press(press_n)
    aim[-1] = 2.0 * (k_z - k.low) / (k.high - k.low) - 1.0
    return aim


def record_case(case: Case) -> dict[str, Any]:
    """Run ``case`` in closed loop with the real env; the call log, the outputs and the inputs' context."""
    from coadapt_study.learning.env import CoAdaptEnv

    protocol = load_protocol(repo_protocols_dir() / case.protocol)
    personas = load_personas()
    params = personas.persona(case.persona)
    tick_s = 1.0 / protocol.learning.agent_rate_hz
    log = CallLog(_participant(params, tick_s, case.seed, personas.questionnaire)).open()
    questionnaires = [protocol.study.pre_questionnaire, protocol.study.post_questionnaire]
    answers: list[dict[str, Any]] = []

    def answer(index: int) -> None:
        log.log(ANSWER, index)
        answers.append(log.inner.answer(questionnaires[index]))

    answer(0)
    rng = np.random.default_rng(case.seed)
    log.read()  # the training screen's "Press ✕ to start"
    for task in case.tasks:
        log.begin_task(task)
        channel = HumanChannel(log, protocol.human.feedback, case.vibrotactile, tick_s)
        env = CoAdaptEnv(task, protocol, channel)
        aim = _converged_action(env, case.protocol)
        for episode in range(case.episodes):
            env.reset(seed=case.seed * 100 + episode)
            mean = min(1.0, episode / AIM_EPISODES) * aim
            done = False
            while not done:
                action = np.clip(mean + rng.normal(0.0, EXPLORATION_SD, env.actions.dim), -1.0, 1.0)
                *_, term, trunc, _ = env.step(action)
                done = term or trunc
            ended = channel.consume_events().end_early
            if episode % 2:
                log.end_episode()  # the session closes some episodes explicitly, the poll closes others
            ended |= log.read().end_early  # "Press ✕ for the next episode"
            if ended:
                break
        env.close()
    answer(1)
    scores = log.inner.source_scores()
    kinds = np.asarray(log.kinds, dtype=np.int8)
    args = np.asarray(log.args, dtype=np.float64)
    obs = args[kinds == OBSERVE]
    return {
        "kinds": kinds,
        "obs_contact": obs[:, 0].astype(np.bool_),
        "obs": obs[:, 1:4],  # human_force_n, dominance, t_s
        "obs_step": obs[:, 4].astype(np.int32),
        "feedback": args[kinds == FEEDBACK, 0],
        "ints": args[(kinds == BEGIN_TASK) | (kinds == ANSWER), 0].astype(np.int32),
        "forces": np.asarray(log.forces, dtype=np.float64),
        "buttons": np.asarray(log.buttons, dtype=np.bool_),
        "params": params.model_dump_json(),
        "mapping": personas.questionnaire.model_dump_json(),
        "questionnaires": json.dumps([q.model_dump(mode="json") for q in questionnaires]),
        "tick_s": tick_s,
        "seed": case.seed,
        "answers": json.dumps(answers),
        "scores": json.dumps(scores),
        "experience": json.dumps([_experience_dict(e) for e in log.inner.experience]),
    }


def _experience_dict(e: Any) -> dict[str, Any]:
    return {name: getattr(e, name) for name in e.__slots__}


def replay(case: dict[str, Any], factory: Any = SyntheticParticipant) -> dict[str, Any]:
    """Make the logged calls of ``case`` on a fresh participant built by ``factory``; what it produced."""
    params = PersonaParams.model_validate_json(str(case["params"]))
    mapping = QuestionnaireMapping.model_validate_json(str(case["mapping"]))
    questionnaires = [Questionnaire.model_validate(q) for q in json.loads(str(case["questionnaires"]))]
    p = factory(
        params, float(case["tick_s"]), seed=int(case["seed"]), persona="reference", questionnaire=mapping
    )
    p.open()
    forces: list[float] = []
    buttons: list[tuple[bool, bool]] = []
    answers: list[dict[str, Any]] = []
    observed = iter(
        zip(case["obs_contact"].tolist(), case["obs"].tolist(), case["obs_step"].tolist(), strict=True)
    )
    feedback = iter(case["feedback"].tolist())
    ints = iter(case["ints"].tolist())
    for kind in case["kinds"].tolist():
        if kind == OBSERVE:
            contact, (own, dominance, t_s), step = next(observed)
            p.observe(
                DisplayPercept(contact=contact, human_force_n=own, dominance=dominance, t_s=t_s, step=step)
            )
        elif kind == FEEDBACK:
            p.send_feedback(next(feedback))
        elif kind == READ:
            cmd = p.read()
            forces.append(cmd.force_n)
            buttons.append((cmd.confirm, cmd.end_early))
        elif kind == NEW_EPISODE:
            p.new_episode()
        elif kind == END_EPISODE:
            p.end_episode()
        elif kind == BEGIN_TASK:
            p.begin_task(next(ints))
        elif kind == ANSWER:
            answers.append(p.answer(questionnaires[next(ints)]))
        else:
            raise ValueError(f"unknown event kind {kind}")
    return {
        "forces": np.asarray(forces, dtype=np.float64),
        "buttons": np.asarray(buttons, dtype=np.bool_),
        "answers": answers,
        "scores": p.source_scores(),
        "experience": [_experience_dict(e) for e in p.experience],
    }


def load_reference(path: Path = REFERENCE_PATH) -> list[dict[str, Any]]:
    """The stored cases, each a dict of :func:`record_case`'s keys."""
    with np.load(path, allow_pickle=False) as data:
        n = int(data["n_cases"])
        return [{k.split("/", 1)[1]: data[k] for k in data.files if k.startswith(f"{i}/")} for i in range(n)]


def save_reference(cases: list[dict[str, Any]], path: Path = REFERENCE_PATH) -> None:
    """Write ``cases`` as one compressed .npz (strings as 0-d unicode arrays)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {f"{i}/{k}": np.asarray(v) for i, c in enumerate(cases) for k, v in c.items()}
    np.savez_compressed(path, n_cases=np.asarray(len(cases)), **arrays)


def wide_cases() -> list[Case]:
    """A wider set than :data:`CASES` for a one-off check (not stored): every persona, both regimes and
    conditions, seeds 0-3, Tasks 1 and 2."""
    return [
        Case(persona, protocol, vibrotactile, seed, (1, 2), 8)
        for persona in ("attentive", "average", "erratic")
        for protocol in ("coadaptation.yaml", "coadaptation-easy.yaml")
        for vibrotactile in (True, False)
        for seed in range(4)
    ]


def main(argv: list[str]) -> None:
    """``python -m tests.human.synthetic.reference [WIDE.npz]``: record :data:`CASES` into the stored
    reference, or :func:`wide_cases` into ``WIDE.npz``."""
    cases, path = (wide_cases(), Path(argv[0])) if argv else (list(CASES), REFERENCE_PATH)
    recorded = [record_case(c) for c in cases]
    save_reference(recorded, path)
    for c, r in zip(cases, recorded, strict=True):
        ends = int(r["buttons"][:, 1].sum())
        print(f"{c}: {len(r['forces'])} reads, {ends} end-early presses")
    print(f"{path}: {path.stat().st_size / 1000:.0f} kB")


if __name__ == "__main__":
    import sys

    main(sys.argv[1:])
