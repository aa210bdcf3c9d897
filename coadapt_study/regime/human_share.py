"""The derived difficulty axis ``regime.human_share``: how much of the missing force the human can add.

Definition (docs/regime.md, "The human's share"). Hold the untrained policy's mean stiffness ``k_u`` (the
middle of ``stiffness_z``) and find, with held-action episodes
(:mod:`coadapt_study.learning.held_action`), the press ``P*`` at which the contact force settles on the
task's reference force. The untrained mean press ``P_u`` (the middle of ``press_force_n``) falls
``P* − P_u`` newtons short; the human's full press adds ``H = human.device.force_max_n``. The share is

    human_share = H / (P* − P_u).

In the contact map ``F ≈ press − c · k_z + b`` the press enters with slope 1 (measured: 1.00 in Task 1,
0.97-1.02 in Tasks 2-3), so this is also the share of the missing contact force that the full press
supplies. At 1 the untrained mean plus the full press lands on the reference; below 1 it falls short
(the AI must learn the rest); above 1 it overshoots. The shipped protocol's share is 0.93-0.96 in
Tasks 1-3.

:func:`apply_human_share` sets the share through the task geometry: ``P* ≈ F_ref + Λ_zz · k_u ·
z_offset − b``, so it moves each task's ``z_offset_m`` (the height of the z reference above the surface,
the anchor of the impedance spring) until the measured share is the target (secant steps on measured
``P*``, the first one from the measured spring gradient ``Λ_zz · k_u``). The reference force, the action
ranges and the human's range stay as they are: only the spring's pull at the surface changes.
``controller.max_position_error_m`` (the norm bound on the position error, where the spring saturates)
must stay above every task's offset, or it would cut the spring in contact and the map with it; it is
raised to the largest offset plus :data:`ERROR_MARGIN_M` where needed, never lowered.

Reachable shares: the schema bounds ``z_offset_m`` and ``max_position_error_m`` by 1 m, so the offset
can rise to 1 m − :data:`ERROR_MARGIN_M`; that is the smallest share (≈ 0.29 in the shipped protocol:
the untrained mean then falls ~340 N short). Below it the AI's own range would give out too: at
``z_offset`` ≈ 1.07 m its strongest action (press 300 N at ``k_z`` 50) no longer reaches 68 N, so no
autonomous policy could succeed (share ≈ 0.26). :func:`apply_human_share` also checks that held action
for every geometry it produces. Large shares need small offsets (``P*`` → ``P_u`` as the offset falls
towards ≈ 0.2 m). The offset is written in steps of 0.1 mm (:data:`OFFSET_DECIMALS`), and one step
moves ``P*`` by ``Λ_zz · k_u · 1e-4`` N, the share by ``share² / H`` times that; so the largest share that
can be set within :data:`SHARE_TOLERANCE` is ``√(SHARE_TOLERANCE · H / (Λ_zz · k_u · 1e-4))`` (≈ 3.4 in
the shipped protocol, :func:`largest_settable_share`). A share above it is refused with the range.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from coadapt_study.errors import ProtocolError
from coadapt_study.learning.held_action import PRESS_LIMIT_N, HeldContact, held_contact, untrained_mean
from coadapt_study.protocol.control import ControllerConfig, TaskReference
from coadapt_study.protocol.loader import protocol_from_mapping
from coadapt_study.protocol.schema import Protocol

KEY = "regime.human_share"
ERROR_MARGIN_M = 0.05  # max_position_error_m - z_offset_m: in contact |e| exceeds the offset by < 1 mm
LOCATE_TOLERANCE_N = 3.0  # P* is first located to within this contact force of the reference, N
REFINE_OFFSETS_N = (-16.0, -8.0, 8.0, 16.0)  # then probed at these presses around it, N
SHARE_TOLERANCE = 0.005  # apply_human_share stops within this of the target share
OFFSET_DECIMALS = 4  # the z offsets written into the protocol, m (0.1 mm)
MAX_PROBES = 12
MAX_STEPS = 8


@dataclass(frozen=True, slots=True)
class ShareMeasurement:
    """The human's share of one task, with the numbers it rests on (forces N, stiffness 1/s², m).

    ``press_to_reference_n`` is ``P*``; ``spring_gradient_n_per_m`` the measured ``Λ_zz · k_u``;
    ``probes``: the held-action episodes run to find ``P*``.
    """

    task: int
    share: float
    press_to_reference_n: float
    untrained_press_n: float
    untrained_stiffness_z: float
    human_max_n: float
    reference_force_n: float
    z_offset_m: float
    spring_gradient_n_per_m: float
    probes: tuple[HeldContact, ...]


def _schema_max(model: type, field: str) -> float:
    """The ``le`` bound of a schema field (the schema is the one home of the bounds)."""
    return min(float(m.le) for m in model.model_fields[field].metadata if getattr(m, "le", None) is not None)


def max_z_offset_m() -> float:
    """The largest z offset the schema lets a geometry have with the error bound above it, m."""
    return min(
        _schema_max(TaskReference, "z_offset_m"),
        _schema_max(ControllerConfig, "max_position_error_m") - ERROR_MARGIN_M,
    )


def press_to_reference(
    protocol: Protocol, task: int, guess_n: float | None = None
) -> tuple[float, list[HeldContact]]:
    """``P*``: the press (N) that, held at the untrained stiffness, settles on the reference force.

    First located with Newton steps on held-action episodes (from ``guess_n``, by default the untrained
    mean plus the human's full press; slope 1; a probe off the surface steps up by twice the reference
    force) to within :data:`LOCATE_TOLERANCE_N`, then read off the least-squares line through probes at
    :data:`REFINE_OFFSETS_N` around it: a sliding tip chatters, and in Tasks 2 and 3 one episode's
    last-second force scatters by 1-3 N about the line.

    Raises:
        ProtocolError: the press needed exceeds :data:`PRESS_LIMIT_N`, or it was not located.
    """
    _, k_u = untrained_mean(protocol)
    f_ref = protocol.tasks.get(task).reference_force_n
    press = (
        guess_n if guess_n is not None else untrained_mean(protocol)[0] + protocol.human.device.force_max_n
    )
    probes: list[HeldContact] = []
    for _ in range(MAX_PROBES):
        probe = held_contact(protocol, task, _within_limit(protocol, task, press), k_u)
        probes.append(probe)
        if probe.in_contact and abs(probe.contact_n - f_ref) <= LOCATE_TOLERANCE_N:
            break
        press += (f_ref - probe.contact_n) if probe.in_contact else 2.0 * f_ref
    else:
        raise ProtocolError(
            f"{KEY}: task {task}: no held press came near {f_ref:g} N in {MAX_PROBES} episodes"
        )
    located = probes[-1].press_n
    for offset in REFINE_OFFSETS_N:
        probes.append(held_contact(protocol, task, _within_limit(protocol, task, located + offset), k_u))
    fit = [p for p in probes[-len(REFINE_OFFSETS_N) - 1 :] if p.in_contact and not p.diverged]
    if len(fit) < 3:
        raise ProtocolError(f"{KEY}: task {task}: held presses near {located:.0f} N lose contact")
    slope, intercept = np.polyfit([p.press_n for p in fit], [p.contact_n for p in fit], 1)
    return float((f_ref - intercept) / slope), probes


def _within_limit(protocol: Protocol, task: int, press: float) -> float:
    if press > PRESS_LIMIT_N:
        raise ProtocolError(
            f"{KEY}: task {task}: the untrained stiffness needs a press above {PRESS_LIMIT_N:.0f} N "
            f"to reach {protocol.tasks.get(task).reference_force_n:g} N "
            f"(z_offset_m {protocol.tasks.get(task).z_offset_m:g})"
        )
    return press


def measure_share(protocol: Protocol, task: int, guess_n: float | None = None) -> ShareMeasurement:
    """The human's share of ``task`` in ``protocol``, measured (a few held-action episodes)."""
    p_u, k_u = untrained_mean(protocol)
    p_star, probes = press_to_reference(protocol, task, guess_n)
    h = protocol.human.device.force_max_n
    share = h / (p_star - p_u) if p_star > p_u else math.inf
    return ShareMeasurement(
        task,
        share,
        p_star,
        p_u,
        k_u,
        h,
        protocol.tasks.get(task).reference_force_n,
        protocol.tasks.get(task).z_offset_m,
        probes[-1].spring_gradient_n_per_m,
        tuple(probes),
    )


def human_share(protocol: Protocol, task: int) -> float:
    """The human's share of ``task`` in ``protocol`` (``inf`` when the untrained mean alone reaches the
    reference)."""
    return measure_share(protocol, task).share


def with_geometry(protocol: Protocol, z_offsets_m: dict[int, float]) -> Protocol:
    """``protocol`` with these tasks' ``z_offset_m`` and the error bound above every offset, validated.

    ``max_position_error_m`` becomes the largest z offset plus :data:`ERROR_MARGIN_M` if it was lower.
    """
    data = protocol.model_dump(mode="python")  # validated without a base_dir: the consent text is not read
    for task, z in z_offsets_m.items():
        data["tasks"][f"task{task}"]["z_offset_m"] = round(float(z), OFFSET_DECIMALS)
    offsets = [t["z_offset_m"] for t in data["tasks"].values()]
    bound = data["controller"]["max_position_error_m"]
    data["controller"]["max_position_error_m"] = max(
        bound, round(max(offsets) + ERROR_MARGIN_M, OFFSET_DECIMALS)
    )
    out = protocol_from_mapping(data, source=KEY)
    return out.model_copy(update={"study": protocol.study})  # the study as loaded (its consent text)


def apply_human_share(protocol: Protocol, share: float, tasks: Iterable[int]) -> Protocol:
    """A protocol whose geometry gives each of ``tasks`` the human's share ``share`` (measured).

    Raises:
        ProtocolError: a share that is not a positive finite number, or one not reachable in a task (the
            message gives the offset it would need and the smallest reachable share), or a geometry at
            which the AI's strongest action cannot reach the reference.
    """
    if isinstance(share, bool) or not (isinstance(share, int | float) and math.isfinite(share) and share > 0):
        raise ProtocolError(f"{KEY}: must be a positive number (got {share!r})")
    out = protocol
    for task in sorted(set(tasks)):
        z = _solve_offset(out, task, float(share))
        out = with_geometry(out, {task: z})
        _check_ai_reaches(out, task, share)
    return out


def largest_settable_share(m: ShareMeasurement) -> float:
    """The largest share an offset on the 0.1 mm grid sets within :data:`SHARE_TOLERANCE`, from the
    measured spring gradient (see the module docstring)."""
    step_n = m.spring_gradient_n_per_m * 10.0**-OFFSET_DECIMALS  # P* change of one offset step, N
    return math.sqrt(SHARE_TOLERANCE * m.human_max_n / step_n) if step_n > 0 else math.inf


def _out_of_range(protocol: Protocol, task: int, share: float, largest: float) -> ProtocolError:
    lowest = smallest_share(protocol, task).share
    return ProtocolError(
        f"{KEY}={share:g} is outside the range task {task} can be set to: {lowest:.3f} to {largest:.2f} "
        f"(above {largest:.2f} a 0.1 mm step of z_offset_m moves the share by more than {SHARE_TOLERANCE:g})"
    )


def _solve_offset(protocol: Protocol, task: int, share: float) -> float:
    """The z offset (m) at which ``task``'s measured share is ``share`` (secant on measured ``P*``; the
    protocol holds the offset on a 0.1 mm grid, so two probes may measure the same geometry).

    Raises:
        ProtocolError: a share above :func:`largest_settable_share` or not reachable (with the range).
    """
    p_u, _ = untrained_mean(protocol)
    target = p_u + protocol.human.device.force_max_n / share
    z_max = max_z_offset_m()
    z = protocol.tasks.get(task).z_offset_m
    m = measure_share(protocol, task)
    largest = largest_settable_share(m)
    if share > largest:
        raise _out_of_range(protocol, task, share, largest)
    points = [(z, m.press_to_reference_n)]
    gradient = m.spring_gradient_n_per_m
    for _ in range(MAX_STEPS):
        if abs(m.share - share) <= SHARE_TOLERANCE:
            return z
        if len(points) >= 2 and points[-1][0] != points[-2][0] and points[-1][1] != points[-2][1]:
            (z0, p0), (z1, p1) = points[-2], points[-1]
            gradient = (p1 - p0) / (z1 - z0)
        if not (math.isfinite(gradient) and gradient > 0):
            raise _out_of_range(protocol, task, share, largest)
        step_to = z + (target - points[-1][1]) / gradient
        if step_to > z_max:
            if z >= z_max - 1e-9:
                raise _unreachable(protocol, task, share, step_to, m)
            step_to = z_max
        if step_to <= 0.0:
            raise ProtocolError(
                f"{KEY}={share:g} is not reachable in task {task}: it needs a z offset at or below 0 m "
                f"(the untrained mean alone would press to the reference)"
            )
        z = step_to
        m = measure_share(
            with_geometry(protocol, {task: z}), task, guess_n=points[-1][1] + gradient * (z - points[-1][0])
        )
        points.append((z, m.press_to_reference_n))
    raise ProtocolError(f"{KEY}={share:g}: task {task}: the z offset did not converge in {MAX_STEPS} steps")


def smallest_share(protocol: Protocol, task: int) -> ShareMeasurement:
    """The share of ``task`` at the highest z offset the schema allows (:func:`max_z_offset_m`).

    Raises:
        ProtocolError: the AI's strongest action no longer reaches the reference there.
    """
    deepest = with_geometry(protocol, {task: max_z_offset_m()})
    m = measure_share(deepest, task)
    _check_ai_reaches(deepest, task, m.share)
    return m


def _unreachable(
    protocol: Protocol, task: int, share: float, needed_m: float, at_max: ShareMeasurement
) -> ProtocolError:
    return ProtocolError(
        f"{KEY}={share:g} is not reachable in task {task}: it needs z_offset_m ≈ {needed_m:.2f} m, above the "
        f"{max_z_offset_m():.2f} m the schema allows with max_position_error_m ≤ "
        f"{_schema_max(ControllerConfig, 'max_position_error_m'):g} m; the smallest reachable share is "
        f"{at_max.share:.3f}"
    )


def _check_ai_reaches(protocol: Protocol, task: int, share: float) -> None:
    """The AI's strongest held action (largest press, smallest k_z) must reach the reference force."""
    a = protocol.learning.actions
    probe = held_contact(protocol, task, a.press_force_n.high, a.stiffness_z.low)
    f_ref = protocol.tasks.get(task).reference_force_n
    if not probe.in_contact or probe.contact_n < f_ref:
        raise ProtocolError(
            f"{KEY}={share:g} is not reachable in task {task}: at z_offset_m "
            f"{protocol.tasks.get(task).z_offset_m:g} the AI's strongest action (press "
            f"{a.press_force_n.high:g} N, k_z {a.stiffness_z.low:g}) reaches only {probe.contact_n:.1f} N "
            f"of the {f_ref:g} N reference"
        )
