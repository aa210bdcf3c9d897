"""The ppo_only arm against the baseline run it is read from, at a longer cap (docs/ablations.md).

Shipped protocol, Tasks 1 and 2, seed 0: trains the baseline and the arm from scratch and checks that
the outcome read from the baseline's run folder equals the trained arm's (tests, doubles included).

PYTHONPATH=$PWD python docs/probes/ppo_only_from_baseline.py 60   # ~3 min on the 2 shared cores
"""

from __future__ import annotations

import dataclasses
import sys
import tempfile
import time
from pathlib import Path

from coadapt_study.ppo.baseline import run_baseline
from coadapt_study.ppo.training import single_thread
from coadapt_study.protocol.loader import default_protocol_path, load_protocol
from coadapt_study.simulate.arms import ArmJob, run_arm
from coadapt_study.simulate.from_baseline import ppo_only_from_baseline


def main(cap: int) -> None:
    """Print one line per (task, seed): both runs' times, their successes, and whether they agree."""
    single_thread()
    path = default_protocol_path()
    proto = load_protocol(path)
    for task, seed in ((1, 0), (2, 0)):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            summary = run_baseline(proto, task, cap, seed, Path(tmp) / "run")
            t_base = time.perf_counter() - t0
            arm = run_arm(ArmJob("ppo_only", task, f"s{seed}", seed, cap, path))
            read = ppo_only_from_baseline(Path(tmp) / "run", task, seed, cap, proto.learning.evaluation)
            same = read == dataclasses.replace(arm, seconds=0.0, source="baseline")
            print(
                f"T{task} s{seed} cap {cap}: baseline {t_base:.0f} s (stable episodes_to_success "
                f"{summary.episodes_to_success}), arm {arm.seconds:.0f} s, first success "
                f"{arm.episodes_to_success}, {len(arm.tests)} tests; read from the baseline == arm: {same}",
                flush=True,
            )


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 60)
