"""``coadapt regime``: the numbers of docs/regime.md's section on the human's share, measured afresh, as
Markdown: which shares a protocol's tasks have, which they can be set to, and the geometry each target
share sets (about a minute of CPU for the page's tasks and shares: a few held-action episodes each).
"""

from __future__ import annotations

from collections.abc import Sequence

from coadapt_study.errors import ProtocolError
from coadapt_study.protocol.loader import load_protocol
from coadapt_study.protocol.schema import Protocol
from coadapt_study.regime.human_share import apply_human_share, measure_share, smallest_share

#: The target shares and the tasks of docs/regime.md's tables.
SHARES = (0.2, 0.3, 0.5, 0.8, 1.0, 1.5)
TASKS = (1, 2, 3)


def parse_shares(text: str) -> tuple[float, ...]:
    """``--share``: target shares, comma-separated, in the order given (each checked by
    :func:`~coadapt_study.regime.human_share.apply_human_share` when its row is measured).

    Raises:
        ProtocolError: an item that is not a number.
    """
    shares = []
    for part in (p.strip() for p in text.split(",")):
        try:
            shares.append(float(part))
        except ValueError:
            raise ProtocolError(f"--share: {part!r} is not a number") from None
    return tuple(shares)


def share_markdown(
    protocol: Protocol | None = None, tasks: Sequence[int] = TASKS, shares: Sequence[float] = SHARES
) -> str:
    """Three tables: each task's share as given, the smallest reachable share, and the geometry that
    :func:`~coadapt_study.regime.human_share.apply_human_share` produces for each of ``shares``."""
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
