"""Same seed, same results: a fingerprint of short training runs, to compare two versions of the code.

``python -m tests.ppo.fingerprint_training OUT.npz [--threads N]`` trains, with fixed seeds,

- a co-adaptive run (Task 1, a scripted 40 N press from 0.5 s, 3 episodes, then a test episode),
- the same run storing the sampled action (the ``disturbance`` arm),
- a PPO-only run (Task 2, 2 episodes, then a test episode),

and writes every episode's recorded per-tick actions, forces and rewards, the final policy parameters
and the test results to ``OUT.npz``. Run it from two checkouts (e.g. before and after a speed change)
and compare with ``python -m tests.ppo.fingerprint_training --compare A.npz B.npz``, which exits 1
unless every array is exactly equal. Used to show that the training speed-ups change no result.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np


def _runs(threads: int | None) -> dict[str, np.ndarray]:
    import torch as th

    if threads is not None:
        th.set_num_threads(threads)
    from coadapt_study.learning.human_seam import ScriptedForce
    from coadapt_study.ppo.training import EpisodeTrainer
    from coadapt_study.protocol.loader import shipped_protocol

    proto = shipped_protocol()
    out: dict[str, np.ndarray] = {}
    plans = [
        ("coadaptive", 1, 11, True, True, 3),
        ("disturbance", 1, 11, True, False, 3),
        ("ppo_only", 2, 12, False, True, 2),
    ]
    for name, task, seed, human, store_executed, episodes in plans:
        press = ScriptedForce(lambda t: 40.0 if t > 0.5 else 0.0) if human else None
        trainer = EpisodeTrainer(proto, task, seed, human=press)
        trainer.model.store_executed = store_executed
        for ep in range(episodes):
            rows = trainer.train_episode().trace.rows
            for key, values in rows.items():
                out[f"{name}/ep{ep}/{key}"] = np.asarray(values, dtype=float)
        test = trainer.test()
        out[f"{name}/test"] = np.array([test.mae_n, test.ratio, float(test.success)])
        for key, value in trainer.model.policy.state_dict().items():
            out[f"{name}/param/{key}"] = value.numpy().copy()
    return out


def _compare(a: str, b: str) -> int:
    x, y = np.load(a), np.load(b)
    bad = sorted(set(x.files) ^ set(y.files))
    bad += [k for k in sorted(set(x.files) & set(y.files)) if not np.array_equal(x[k], y[k], equal_nan=True)]
    for k in bad:
        print(f"differs: {k}")
    print(f"{len(x.files)} arrays, {len(bad)} differ")
    return 1 if bad else 0


def main(argv: list[str] | None = None) -> int:
    """Write a fingerprint, or compare two."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?")
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--compare", nargs=2, metavar=("A", "B"))
    args = ap.parse_args(argv)
    if args.compare:
        return _compare(*args.compare)
    if not args.out:
        ap.error("OUT.npz is required")
    np.savez(args.out, **_runs(args.threads))
    return 0


if __name__ == "__main__":
    sys.exit(main())
