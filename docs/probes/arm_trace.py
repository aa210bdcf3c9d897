"""Follow one participant arm update by update (docs/ablations.md): corr(advantage, human press), contact,
value vs returns, and the policy's own press in training and in the autonomous test.

    PYTHONPATH=$PWD python docs/probes/arm_trace.py   # Tasks 1, 2: coadaptive, disturbance, teacher
"""

from __future__ import annotations

import numpy as np

from coadapt_study.ppo.training import EpisodeTrainer
from coadapt_study.protocol import default_protocol_path, load_protocol
from coadapt_study.simulate.arms import ArmJob, TeacherForce, participant_channel, teacher_press_n


def trace(task: int, arm: str, episodes: int, seed: int = 1, index: int = 1) -> list[str]:
    """One line per human-phase episode of participant ``index`` of cohort 0 (vibrotactile)."""
    protocol = load_protocol()
    trainer = EpisodeTrainer(protocol, task, seed)
    trainer.model.store_executed = arm in ("coadaptive", "scripted_teacher")
    job = ArmJob(arm, task, f"P{index + 1:02d}", seed, episodes, default_protocol_path(), 0, index, True)
    teacher = TeacherForce()
    trainer.set_human(teacher if arm == "scripted_teacher" else participant_channel(job, protocol))
    lines = []
    for episode in range(1, episodes + 1):
        teacher.press_n = teacher_press_n(episode, episodes, protocol.human.device.force_max_n)
        ticks: list[tuple[float, bool]] = []
        done = trainer.train_episode(on_step=lambda i, t=ticks: t.append((i["f_human_n"], i["contact"])))
        h = np.array([t[0] for t in ticks])
        contact = float(np.mean([t[1] for t in ticks]))
        buf = trainer.model.rollout_buffer
        adv, ret, val = (buf.advantages.reshape(-1), buf.returns.reshape(-1), buf.values.reshape(-1))
        corr = float(np.corrcoef(adv, h)[0, 1]) if h.std() > 0 else float("nan")
        test = trainer.test()
        lines.append(
            f"ep{episode:2d}: corr(A, h) {corr:+.2f}  mean h {h.mean():5.1f} N  contact {contact:.2f}  "
            f"V {val.mean():6.1f} vs return {ret.mean():6.1f}  "
            f"own press train {done.summary.f_ai_mean_n:5.1f} N test {test.summary.f_ai_mean_n:5.1f} N  "
            f"test MAE ratio {test.ratio:.2f}"
        )
    return lines


if __name__ == "__main__":
    for task, n in ((1, 10), (2, 15)):
        for arm in ("coadaptive", "disturbance", "scripted_teacher"):
            print(f"task {task} {arm}")
            print("\n".join(trace(task, arm, n)), flush=True)
