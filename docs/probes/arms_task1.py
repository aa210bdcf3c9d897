"""More units for the Task-1 arms (docs/ablations.md, second run): participants 3-5 of cohort 0, seeds 2-4.

PYTHONPATH=$PWD python docs/probes/arms_task1.py OUT_FOLDER   # ~13 min on the 2 shared cores
"""

from __future__ import annotations

import sys
from pathlib import Path

from coadapt_study.protocol import default_protocol_path, load_protocol
from coadapt_study.simulate.arms import ARMS, ArmOutcome, arms_markdown, plan_arm_jobs, write_comparison
from coadapt_study.simulate.executors import run_local

if __name__ == "__main__":
    out = Path(sys.argv[1])
    path = default_protocol_path()
    people = [("P03", 2, True), ("P04", 3, False), ("P05", 4, True)]
    jobs = plan_arm_jobs(load_protocol(path), path, [1], ARMS, [2, 3, 4], people, 0, {1: 40})
    results = run_local(jobs, 2)
    outcomes = [ArmOutcome.from_dict(r.detail) for r in results if r.ok]
    write_comparison(outcomes, out)
    (out / "arms.md").write_text(arms_markdown(outcomes, {(o.arm, o.task): 40 for o in outcomes}))
    print((out / "arms_detail.csv").read_text())
