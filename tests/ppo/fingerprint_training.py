"""Same seed, same results: a fingerprint of short training runs, recorded to hold the PPO path to.

``python -m tests.ppo.fingerprint_training --record tests/ppo/data/fingerprint.json`` trains, with fixed
seeds, the runs of :data:`PLANS` (each a few episodes of Task 1 or 2 with a scripted human where it has
one, then a test episode) and writes the SHA-256 of every recorded array (per-tick actions, forces and
rewards of every episode, the final policy parameters, the test result) with the kind of CPU it ran on.
``tests/ppo/test_fingerprint.py`` trains the same runs and requires every hash to be equal on the same
kind of CPU: torch and numba pick CPU-specific kernels, which round differently, so results are
reproducible bit for bit on one kind of CPU only. ``OUT.npz`` (without ``--record``) writes the arrays
themselves, and ``--compare A.npz B.npz`` compares two such files (exit 1 unless all are equal).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import platform
import sys
from pathlib import Path

import numpy as np

#: (name, task, seed, scripted human, rule keyword arguments, episodes)
PLANS: tuple[tuple[str, int, int, bool, dict, int], ...] = (
    ("coadaptive_recomputed", 1, 11, True, {"importance": "recomputed"}, 3),
    ("coadaptive_behaviour", 1, 11, True, {"importance": "behaviour"}, 3),
    ("coadaptive_decoupled", 1, 11, True, {"importance": "decoupled"}, 3),
    ("disturbance", 1, 11, True, {"store_executed": False}, 3),
    ("dapg", 1, 11, True, {"store_executed": False, "demonstrations": "dapg", "bc_epochs": 5}, 2),
    ("bc", 1, 11, True, {"store_executed": False, "demonstrations": "bc", "policy_gradient": False}, 2),
    ("ppo_only", 2, 12, False, {}, 2),
)


def cpu_kind() -> str:
    """The kind of CPU the kernels are chosen for: machine, torch's CPU capability, LLVM's host CPU."""
    import llvmlite.binding as llvm
    import torch as th

    return f"{platform.machine()}/{th.backends.cpu.get_cpu_capability()}/{llvm.get_host_cpu_name()}"


def runs() -> dict[str, np.ndarray]:
    """Every array of the plans' runs, by name (``plan/ep0/f_meas_n``, ``plan/param/...``, ``plan/test``)."""
    from coadapt_study.learning.human_seam import ScriptedForce
    from coadapt_study.ppo.algorithm import LearningRule
    from coadapt_study.ppo.training import EpisodeTrainer
    from coadapt_study.protocol.loader import shipped_protocol

    proto = shipped_protocol()
    out: dict[str, np.ndarray] = {}
    for name, task, seed, human, rule, episodes in PLANS:
        press = ScriptedForce(lambda t: 40.0 if t > 0.5 else 0.0) if human else None
        trainer = EpisodeTrainer(proto, task, seed, human=press)
        trainer.model.rule = LearningRule(**rule)
        for ep in range(episodes):
            rows = trainer.train_episode().trace.rows
            for key, values in rows.items():
                out[f"{name}/ep{ep}/{key}"] = np.asarray(values, dtype=float)
        test = trainer.test()
        out[f"{name}/test"] = np.array([test.mae_n, test.ratio, float(test.success)])
        for key, value in trainer.model.policy.state_dict().items():
            out[f"{name}/param/{key}"] = value.numpy().copy()
    return out


def digests(arrays: dict[str, np.ndarray]) -> dict[str, str]:
    """SHA-256 of each array's dtype, shape and bytes."""
    out = {}
    for key, a in sorted(arrays.items()):
        a = np.ascontiguousarray(a)
        out[key] = hashlib.sha256(f"{a.dtype.str}{a.shape}".encode() + a.tobytes()).hexdigest()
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
    """Record a fingerprint, write the arrays, or compare two array files."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?")
    ap.add_argument("--record", type=Path, metavar="JSON")
    ap.add_argument("--compare", nargs=2, metavar=("A", "B"))
    args = ap.parse_args(argv)
    if args.compare:
        return _compare(*args.compare)
    import torch as th

    th.set_num_threads(1)  # as the simulation jobs (ppo/training.single_thread)
    if args.record:
        record = {"cpu": cpu_kind(), "threads": 1, "arrays": digests(runs())}
        args.record.parent.mkdir(parents=True, exist_ok=True)
        args.record.write_text(json.dumps(record, indent=1) + "\n")
        return 0
    if not args.out:
        ap.error("OUT.npz, --record JSON or --compare A B is required")
    np.savez(args.out, **runs())
    return 0


if __name__ == "__main__":
    sys.exit(main())
