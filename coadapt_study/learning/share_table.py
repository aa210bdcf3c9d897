"""The numbers of docs/regime.md's section on the human's share, measured afresh, as markdown.

Reproduce::

    python -c "from coadapt_study.learning.share_table import share_markdown; print(share_markdown())"

(about a minute of CPU: a few held-action episodes per task and share).
"""

from __future__ import annotations

from collections.abc import Sequence

from coadapt_study.errors import ProtocolError
from coadapt_study.learning.human_share import apply_human_share, measure_share, smallest_share
from coadapt_study.protocol.loader import load_protocol
from coadapt_study.protocol.schema import Protocol

SHARES = (0.2, 0.3, 0.5, 0.8, 1.0, 1.5)
TASKS = (1, 2, 3)


def share_markdown(
    protocol: Protocol | None = None, tasks: Sequence[int] = TASKS, shares: Sequence[float] = SHARES
) -> str:
    """Three tables: each task's share as given, the smallest reachable share, and the geometry that
    :func:`~coadapt_study.learning.human_share.apply_human_share` produces for each of ``shares``."""
    protocol = protocol if protocol is not None else load_protocol()
    lines = [
        "| task | z_offset_m | P* (N) | Λ_zz·k_u (N/m) | human_share | smallest reachable share |",
        "|---|---|---|---|---|---|",
    ]
    for task in tasks:
        m = measure_share(protocol, task)
        low = smallest_share(protocol, task)
        lines.append(
            f"| {task} | {m.z_offset_m:g} | {m.press_to_reference_n:.1f} | {m.spring_gradient_n_per_m:.0f} "
            f"| {m.share:.3f} | {low.share:.3f} (z_offset_m {low.z_offset_m:g}) |"
        )
    lines += [
        "",
        "| target share | task | z_offset_m | max_position_error_m | measured share |",
        "|---|---|---|---|---|",
    ]
    for share in shares:
        for task in tasks:
            try:
                q = apply_human_share(protocol, share, [task])
            except ProtocolError as exc:
                lines.append(f"| {share:g} | {task} | not reachable | – | {str(exc).split(': ', 1)[1]} |")
                continue
            measured = measure_share(q, task).share
            lines.append(
                f"| {share:g} | {task} | {q.tasks.get(task).z_offset_m:g} | "
                f"{q.controller.max_position_error_m:g} | {measured:.3f} |"
            )
    return "\n".join(lines) + "\n"
