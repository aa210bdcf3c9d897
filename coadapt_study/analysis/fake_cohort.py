"""A synthetic cohort written as files in the recording contract's format (for tests and benchmarks).

The numbers are random but shaped like the study's: 250 agent ticks per episode at 50 Hz, the human's
share of the press force shrinking over the episodes (so dominance C rises towards 1, with an early dip
in task 3), the force error shrinking as the policy improves, test errors that depend on a per-person
"teaching skill" and task difficulty (all pass task 1, weaker participants fail later tasks),
participants with vibrotactile feedback adapting somewhat faster, PPO-only baselines needing hundreds
of episodes, and a retrain of the worst failing participant from task 2 on.

Nothing here imports the simulator; the physics is a caricature, not a model.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from datetime import UTC, datetime, timedelta
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from coadapt_study.recording.records import (
    EPISODE_COLUMNS,
    EPISODES_FILE,
    EVENTS_FILE,
    MANIFEST_FILE,
    QUESTIONNAIRE_COLUMNS,
    QUESTIONNAIRES_FILE,
    REGISTRY_COLUMNS,
    REGISTRY_FILE,
    REWARD_TERMS,
    RUN_CURVE_COLUMNS,
    RUN_CURVE_FILE,
    RUN_SUMMARY_FILE,
    RUN_SUMMARY_KEYS,
    RUN_TRACE_FILE,
    STEP_COLUMNS,
    STEPS_DIR,
    steps_filename,
)

AGENT_HZ = 50.0
STEPS_PER_EPISODE = 250
REFERENCE_FORCE_N = 20.0
SUCCESS_THRESHOLD = 0.12
BASELINE_EPISODES = (600, 700, 400)  # per task, as in the paper (cycled for more tasks)
RETRAIN_EPISODES = 150
TEST_EVERY = 10
PRE_ID, POST_ID = "pre", "post_task2"

CONDITIONS = (
    {"id": "vibrotactile_visual", "label": "Vibrotactile + visual", "vibrotactile": True},
    {"id": "visual", "label": "Visual only", "vibrotactile": False},
)

# id, text, group, type, probability of agreeing, asked only with vibrotactile feedback
POST_ITEMS = (
    ("vib_intuitive", "Vibrotactile feedback was intuitive.", "feedback", "likert", 0.7, True),
    (
        "vib_helpful",
        "Vibrotactile feedback helped me improve my performance.",
        "feedback",
        "likert",
        0.9,
        True,
    ),
    (
        "vib_engaging",
        "I felt more engaged when vibrotactile feedback was used.",
        "feedback",
        "likert",
        0.8,
        True,
    ),
    ("display_clear", "The dominance display was easy to read.", "feedback", "likert", 0.75, False),
    ("comfortable", "I felt more comfortable with the task over time.", "adaptation", "likert", 0.9, False),
    ("joystick", "I learned to use the joystick more effectively.", "adaptation", "likert", 1.0, False),
    (
        "robot_reactions",
        "Over time I better understood the robot's reactions.",
        "adaptation",
        "likert",
        0.9,
        False,
    ),
    ("satisfied", "I was satisfied with the robot's responses.", "agency_trust", "likert", 0.9, False),
    (
        "collab_intuitive",
        "The collaboration with the robot felt intuitive.",
        "agency_trust",
        "likert",
        0.8,
        False,
    ),
    ("contributed", "My input contributed to the task's success.", "agency_trust", "likert", 0.7, False),
    ("in_control", "I felt in control most of the time.", "agency_trust", "likert", 0.2, False),
    ("preferred_channel", "Which feedback channel did you rely on most?", "feedback", "choice", 0.0, False),
    ("comments", "Any comments on the tasks or the feedback?", "open", "free_text", 0.0, False),
)
_COMMENTS = (
    "The vibration made it easy to find the right force.",
    "Task 2 was harder because the robot was moving.",
    "I stopped pushing once the score was high.",
    "",
)


@dataclass(frozen=True, slots=True)
class FakeCohort:
    """Where the generated files are."""

    data: Path  # participants/
    baseline: Path  # runs/
    participants: list[str]
    tasks: int
    episodes: int  # human-phase episode limit per task
    files: int  # files written


def fake_protocol(tasks: int, episodes: int) -> dict:
    """The slice of a protocol mapping the analysis reads (copied into every manifest)."""
    return {
        "version": "fake-cohort-1",
        "learning": {"evaluation": {"success_threshold": SUCCESS_THRESHOLD}},
        "study": {
            "blocks": [
                {"task": t, "max_episodes": episodes, "selected_only": False} for t in range(1, tasks + 1)
            ],
            "conditions": [{**c, "cap": 1000} for c in CONDITIONS],
            "pre_questionnaire": {
                "id": PRE_ID,
                "items": [
                    {
                        "id": "prior_joystick_use",
                        "text": "How often have you used a joystick?",
                        "group": "prior_experience",
                        "type": "likert",
                    },
                ],
            },
            "post_questionnaire": {
                "id": POST_ID,
                "items": [
                    {"id": i, "text": text, "group": g, "type": kind} for i, text, g, kind, _, _ in POST_ITEMS
                ],
            },
        },
    }


def generate_cohort(
    root: Path,
    participants: int = 10,
    tasks: int = 3,
    episodes: int = 10,
    seed: int = 0,
    *,
    steps: int = STEPS_PER_EPISODE,
    baseline_seeds: int = 3,
    baseline_episodes: int | None = None,
    end_early: bool = True,
    retrain: bool = True,
) -> FakeCohort:
    """Write ``root/participants/`` and ``root/runs/``; returns their paths and the file count.

    ``episodes`` is each task's human-phase limit; with ``end_early`` some participants stop sooner.
    ``baseline_episodes`` overrides the paper's 600/700/400 PPO-only episodes per task.
    """
    rng = np.random.default_rng(seed)
    root = Path(root)
    data, runs = root / "participants", root / "runs"
    data.mkdir(parents=True, exist_ok=True)
    runs.mkdir(parents=True, exist_ok=True)
    writer = _Writer()
    protocol = fake_protocol(tasks, episodes)
    width = max(2, len(str(participants)))
    ids = [f"P{i + 1:0{width}d}" for i in range(participants)]
    t0 = datetime(2025, 3, 1, 9, 0, tzinfo=UTC)
    registry, failing = [], {t: [] for t in range(1, tasks + 1)}

    for i, pid in enumerate(ids):
        cond = CONDITIONS[i % len(CONDITIONS)]
        skill = float(rng.uniform(0.05, 1.0))
        folder = data / pid
        (folder / STEPS_DIR).mkdir(parents=True, exist_ok=True)
        started = t0 + timedelta(days=i)
        manifest = {
            "participant": pid,
            "session": 1,
            "condition": cond["id"],
            "protocol": protocol,
            "seeds": {"numpy": seed * 1000 + i, "torch": seed * 1000 + i},
            "device": "synthetic",
            "started_at": started.isoformat(),
        }
        writer.json(folder / MANIFEST_FILE, manifest)
        rows = []
        for task in range(1, tasks + 1):
            block = _participant_task(
                rng, writer, folder, pid, cond, skill, task, episodes, steps, end_early, started
            )
            rows += block
            test = block[-1]
            if not test["success"]:
                failing[task].append(
                    (test["force_mae_ratio"], pid, sum(r["phase"] == "human" for r in block), block)
                )
        writer.csv(folder / EPISODES_FILE, pd.DataFrame(rows, columns=EPISODE_COLUMNS))
        writer.csv(folder / QUESTIONNAIRES_FILE, _questionnaires(rng, pid, cond))
        events = [
            {"time": started.isoformat(), "participant": pid, "session": 1, "event": "session_started",
             "condition": cond["id"]},
            {"time": (started + timedelta(hours=2)).isoformat(), "participant": pid, "session": 1,
             "event": "session_ended", "status": "completed"},
        ]  # fmt: skip
        (folder / EVENTS_FILE).write_text("".join(json.dumps(e) + "\n" for e in events), encoding="utf-8")
        writer.files += 1
        registry.append(
            {
                "participant": pid,
                "condition": cond["id"],
                "status": "completed",
                "sessions": 1,
                "updated_at": (started + timedelta(hours=2)).isoformat(),
            }
        )
    writer.csv(data / REGISTRY_FILE, pd.DataFrame(registry, columns=REGISTRY_COLUMNS))

    for task in range(1, tasks + 1):
        n_b = baseline_episodes or BASELINE_EPISODES[(task - 1) % len(BASELINE_EPISODES)]
        for s in range(baseline_seeds):
            _run(
                rng,
                writer,
                runs / f"T{task}-s{s}",
                "baseline",
                task,
                s,
                n_b,
                steps,
                prior=0,
                start_return=None,
            )
        if retrain and task >= 2 and failing[task]:
            _, pid, prior, block = max(failing[task], key=lambda f: f[0])
            last_return = [r["return"] for r in block if r["phase"] == "human"][-1]
            _run(
                rng,
                writer,
                data / pid / "retrain" / f"task{task}",
                "retrain",
                task,
                0,
                RETRAIN_EPISODES,
                steps,
                prior=prior,
                start_return=last_return,
            )
    return FakeCohort(
        data=data, baseline=runs, participants=ids, tasks=tasks, episodes=episodes, files=writer.files
    )


# --- one participant's task block ---------------------------------------------------------------------


def _participant_task(
    rng, writer, folder, pid, cond, skill, task, episodes, steps, end_early, started
) -> list[dict]:
    difficulty = 1.0 + 0.5 * (task - 1)
    speed = 0.8 if cond["vibrotactile"] else 1.0
    tau = max(0.8, episodes * (0.10 + 0.22 * (1 - skill)) * np.sqrt(difficulty) * speed)
    n_human = episodes
    if end_early and episodes > 3 and rng.random() < 0.4:
        n_human = int(rng.integers(max(2, int(0.6 * episodes)), episodes))
    test_ratio = 0.03 + 0.09 * (1 - skill) * difficulty + abs(rng.normal(0, 0.01))
    k_final = rng.normal(103.0 - 2.0 * (task - 1), 1.6)
    h_base = float(np.clip(0.75 - 0.2 * skill + rng.normal(0, 0.05), 0.3, 0.9))
    rows, clock = [], started + timedelta(minutes=10 * task)
    for ep in range(1, n_human + 2):
        phase = "human" if ep <= n_human else "test"
        p = 1 - np.exp(-min(ep, n_human) / tau)
        if phase == "human":
            share = h_base * (1 - p) + 0.03
            if task >= 3:  # the paper's fig. 11: C first dips, then rises
                centre, width = 1 + 0.15 * episodes, max(1.2, 0.1 * episodes)
                share += 0.3 * np.exp(-(((ep - centre) / width) ** 2))
            ratio = test_ratio + 0.45 * (1 - p) + abs(rng.normal(0, 0.01))
        else:
            share, ratio = 0.0, test_ratio
        stiffness = k_final + (60.0 - k_final) * (1 - p)
        frame = _episode_steps(
            rng,
            pid,
            task,
            phase,
            1 if phase == "test" else ep,
            steps,
            ratio,
            float(np.clip(share, 0, 0.95)),
            stiffness,
            cond["vibrotactile"],
            progress=p,
        )
        writer.parquet(folder / STEPS_DIR / steps_filename(task, phase, 1 if phase == "test" else ep), frame)
        row = _episode_row(frame, pid, cond["id"], task, phase, 1 if phase == "test" else ep, clock)
        row["ended_early"] = phase == "human" and ep == n_human and n_human < episodes
        rows.append(row)
        clock += timedelta(seconds=steps / AGENT_HZ + 8)
    return rows


def _episode_steps(
    rng, who, task, phase, episode, steps, ratio, share, stiffness, vibrotactile, progress
) -> dict:
    t = np.arange(steps) / AGENT_HZ
    f_ref = np.full(steps, REFERENCE_FORCE_N)
    transient = REFERENCE_FORCE_N * np.exp(-t / 0.15)
    shape = rng.choice([-1.0, 1.0]) * 0.6 + _ar_noise(rng, steps, 0.9)
    if task >= 2:
        shape += (0.8 if task == 2 else 1.0) * np.sin(2 * np.pi * t / 2.5 + rng.uniform(0, np.pi))
    target = max(ratio * REFERENCE_FORCE_N - transient.mean(), 0.05)
    shape *= target / max(np.abs(shape).mean(), 1e-9)
    error = transient + shape
    f_meas = np.maximum(f_ref - error, 0.0)
    error = f_ref - f_meas
    press = f_meas + 4.0 + 0.3 * _ar_noise(rng, steps, 0.95)
    f_human = (
        np.maximum(share * press + share * 1.5 * _ar_noise(rng, steps, 0.9), 0.0)
        if share > 0
        else np.zeros(steps)
    )
    f_ai = np.maximum(press - f_human, 0.0)
    k_z = stiffness + rng.normal(0, 0.5, steps)
    window = 25
    cs_ai = np.concatenate([[0.0], np.cumsum(f_ai**2)])
    cs_h = np.concatenate([[0.0], np.cumsum(f_human**2)])
    lo = np.maximum(np.arange(steps) + 1 - window, 0)
    cnt = np.arange(steps) + 1 - lo
    rms_ai = np.sqrt((cs_ai[1:] - cs_ai[lo]) / cnt)
    rms_h = np.sqrt((cs_h[1:] - cs_h[lo]) / cnt)
    dom_run = np.where(rms_ai + rms_h > 0, rms_ai / np.maximum(rms_ai + rms_h, 1e-12), 1.0)
    rumble = (
        (0.75 * np.exp(-(error**2) / (2 * 12**2)) + np.exp(-(error**2) / (2 * 6**2))) / 1.75
        if vibrotactile
        else np.zeros(steps)
    )
    if phase == "test":
        rumble = np.zeros(steps)
    phase_angle = 2 * np.pi * t / 5.0
    x = 0.45 + (0.1 * np.cos(phase_angle) if task >= 3 else 0.0) * np.ones(steps)
    y = (
        0.15 * np.sin(phase_angle) if task == 2 else 0.1 * np.sin(phase_angle) if task >= 3 else 0.0
    ) * np.ones(steps)
    r_force = 1.0 * np.exp(-((error / (0.1 * REFERENCE_FORCE_N)) ** 2))
    r_position = -0.05 * np.abs(rng.normal(0, 0.01, steps))
    r_force_rate = -0.02 * np.abs(np.diff(f_meas, prepend=f_meas[0]))
    r_velocity = (
        -0.05 * (1 - progress) * np.abs(rng.normal(0, 0.2, steps))
        if phase == "human"
        else -0.001 * np.ones(steps)
    )
    r_band = 0.5 * np.exp(-(error**2) / (2 * 2.0**2))
    reward = r_force + r_position + r_force_rate + r_velocity + r_band
    task3 = task >= 3
    return {
        "participant": np.full(steps, who, dtype=object),
        "session": np.ones(steps, dtype=np.int64),
        "task": np.full(steps, task, dtype=np.int64),
        "phase": np.full(steps, phase, dtype=object),
        "episode": np.full(steps, episode, dtype=np.int64),
        "step": np.arange(steps, dtype=np.int64),
        "t_s": t,
        "f_ai_n": f_ai,
        "f_human_n": f_human,
        "f_press_n": f_ai + f_human,
        "f_cmd_z_n": -(f_ai + f_human) - 2.0,
        "f_meas_n": f_meas,
        "f_ref_n": f_ref,
        "force_error_n": error,
        "stiffness_z": k_z,
        "stiffness_x": np.full(steps, 180.0 if task3 else 300.0) + (rng.normal(0, 2, steps) if task3 else 0),
        "stiffness_y": np.full(steps, 180.0 if task3 else 300.0) + (rng.normal(0, 2, steps) if task3 else 0),
        "f_ai_x_n": rng.normal(0, 1.0, steps) if task3 else np.zeros(steps),
        "f_ai_y_n": rng.normal(0, 1.0, steps) if task3 else np.zeros(steps),
        "rumble": rumble,
        "dominance_running": dom_run,
        "reward": reward,
        "r_force": r_force,
        "r_position": r_position,
        "r_force_rate": r_force_rate,
        "r_velocity": r_velocity,
        "r_band": r_band,
        "tool_x_m": x,
        "tool_y_m": y,
        "tool_z_m": -f_meas / 2.0e4,
        "contact": f_meas > 0.5,
    }


def _episode_row(
    frame: dict, pid: str, condition: str, task: int, phase: str, episode: int, clock: datetime
) -> dict:
    steps = frame["t_s"].size
    f_ai, f_h = frame["f_ai_n"], frame["f_human_n"]
    rms_ai, rms_h = np.sqrt(np.mean(f_ai**2)), np.sqrt(np.mean(f_h**2))
    mae = float(np.mean(np.abs(frame["force_error_n"])))
    ratio = mae / float(np.mean(frame["f_ref_n"]))
    return {
        "participant": pid,
        "session": 1,
        "condition": condition,
        "task": task,
        "phase": phase,
        "episode": episode,
        "steps": steps,
        "return": float(frame["reward"].sum()),
        **{term: float(frame[term].sum()) for term in REWARD_TERMS},
        "dominance": float(rms_ai / (rms_ai + rms_h)) if rms_ai + rms_h > 0 else 1.0,
        "force_mae_n": mae,
        "force_mae_ratio": ratio,
        "success": bool(ratio <= SUCCESS_THRESHOLD),
        "stiffness_z_mean": float(frame["stiffness_z"].mean()),
        "f_ai_mean_n": float(f_ai.mean()),
        "f_human_mean_n": float(f_h.mean()),
        "duration_s": steps / AGENT_HZ + 0.3,
        "ended_early": False,
        "started_at": clock.isoformat(),
        "ended_at": (clock + timedelta(seconds=steps / AGENT_HZ)).isoformat(),
    }


def _ar_noise(rng, n: int, phi: float) -> np.ndarray:
    """Unit-variance AR(1) noise (smooth, like a force signal), via an IIR filter on white noise."""
    white = rng.normal(0, np.sqrt(1 - phi**2), n)
    out = np.empty(n)
    acc = rng.normal()
    for i in range(n):  # n = 250: cheap
        acc = phi * acc + white[i]
        out[i] = acc
    return out


def _questionnaires(rng, pid: str, cond: dict) -> pd.DataFrame:
    rows = [(pid, PRE_ID, "prior_joystick_use", str(int(rng.integers(1, 6))))]
    for item, _text, _group, kind, p_agree, vib_only in POST_ITEMS:
        if vib_only and not cond["vibrotactile"]:
            continue
        if kind == "likert":
            u = rng.random()
            value = (
                int(rng.integers(4, 6))
                if u < p_agree
                else 3
                if u < p_agree + (1 - p_agree) / 2
                else int(rng.integers(1, 3))
            )
            rows.append((pid, POST_ID, item, str(value)))
        elif kind == "choice":
            options = ["vibration", "display", "both"] if cond["vibrotactile"] else ["display"]
            rows.append((pid, POST_ID, item, str(rng.choice(options))))
        else:
            text = str(rng.choice(_COMMENTS))
            if text:
                rows.append((pid, POST_ID, item, text))
    return pd.DataFrame(rows, columns=QUESTIONNAIRE_COLUMNS)


# --- autonomous runs ----------------------------------------------------------------------------------


def _run(
    rng, writer, folder: Path, kind: str, task: int, seed: int, n: int, steps: int, prior: int, start_return
):
    folder.mkdir(parents=True, exist_ok=True)
    ep = np.arange(1, n + 1, dtype=float)
    tau = n / (4.0 if kind == "baseline" else 3.0)
    r_max = 0.85 * steps * 1.5
    if start_return is None:
        ret = r_max * (1 - np.exp(-ep / tau)) - 0.3 * steps * np.exp(-ep / (tau / 3))
    else:
        ret = start_return + (r_max - start_return) * (1 - np.exp(-ep / tau))
    ret = ret + rng.normal(0, 0.04 * steps, n)
    final_ratio = (0.035 if kind == "baseline" else 0.03) + 0.005 * (task - 1) + abs(rng.normal(0, 0.003))
    start_ratio = 0.6 if kind == "baseline" else 0.2
    curve = pd.DataFrame(
        {
            "episode": ep.astype(int),
            "return": ret,
            **{
                term: ret / steps * w
                for term, w in zip(REWARD_TERMS, (0.6, -0.01, -0.02, -0.03, 0.4), strict=True)
            },
            "stiffness_z_mean": 60.0 + 10 * (task - 1) + rng.normal(0, 1.0, n) + 5 * np.exp(-ep / tau),
            "f_ai_mean_n": REFERENCE_FORCE_N + 4 + rng.normal(0, 0.3, n),
        }
    )
    tests = (ep % TEST_EVERY) == 0
    ratio = (
        final_ratio + (start_ratio - final_ratio) * np.exp(-ep / (tau / 1.5)) + np.abs(rng.normal(0, 0.01, n))
    )
    curve["test_mae_ratio"] = np.where(tests, ratio, np.nan)
    curve["test_mae_n"] = curve["test_mae_ratio"] * REFERENCE_FORCE_N
    curve["success"] = np.where(tests, ratio <= SUCCESS_THRESHOLD, None)
    writer.csv(folder / RUN_CURVE_FILE, curve[RUN_CURVE_COLUMNS])
    test_eps, test_ok = ep[tests], (ratio <= SUCCESS_THRESHOLD)[tests]
    ets = None
    for j in range(test_ok.size):
        if test_ok[j:].all():
            ets = int(test_eps[j])
            break
    trace = _episode_steps(
        rng,
        f"{kind}-{task}-{seed}",
        task,
        "test",
        1,
        steps,
        final_ratio,
        0.0,
        62.0 + 10 * (task - 1) if kind == "baseline" else 95.0,
        False,
        progress=1.0,
    )
    trace["participant"] = np.full(steps, folder.name, dtype=object)
    writer.parquet(folder / RUN_TRACE_FILE, trace)
    mae = float(np.mean(np.abs(trace["force_error_n"])))
    summary = {
        "kind": kind,
        "task": task,
        "seed": seed,
        "episodes": n,
        "episodes_to_success": ets,
        "prior_episodes": prior,
        "total_episodes_to_success": prior + ets if ets is not None else None,
        "final_test_mae_n": mae,
        "final_test_mae_ratio": mae / REFERENCE_FORCE_N,
        "final_success": bool(mae / REFERENCE_FORCE_N <= SUCCESS_THRESHOLD),
        "stiffness_z_final": float(np.mean(trace["stiffness_z"])),
        "f_ai_final_n": float(np.mean(trace["f_ai_n"])),
    }
    assert set(summary) == set(RUN_SUMMARY_KEYS)
    writer.json(folder / RUN_SUMMARY_FILE, summary)


# --- file writing -------------------------------------------------------------------------------------


_STEP_SCHEMA = pa.schema(
    [
        pa.field(
            c,
            pa.string()
            if c in ("participant", "phase")
            else pa.int64()
            if c in ("session", "task", "episode", "step")
            else pa.bool_()
            if c == "contact"
            else pa.float64(),
        )
        for c in STEP_COLUMNS
    ]
)


class _Writer:
    """Counts the files it writes."""

    def __init__(self) -> None:
        self.files = 0

    def parquet(self, path: Path, columns: dict) -> None:
        arrays = [pa.array(np.asarray(columns[c]), type=_STEP_SCHEMA.field(c).type) for c in STEP_COLUMNS]
        pq.write_table(pa.Table.from_arrays(arrays, schema=_STEP_SCHEMA), path)
        self.files += 1

    def csv(self, path: Path, frame: pd.DataFrame) -> None:
        frame.to_csv(path, index=False)
        self.files += 1

    def json(self, path: Path, payload: dict) -> None:
        path.write_text(json.dumps(payload, indent=2), encoding="utf-8")
        self.files += 1
