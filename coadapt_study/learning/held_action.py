"""One episode with the agent's action held constant: the contact force that action settles to.

This is the held-action map of docs/regime.md and tests/learning/test_regime.py: a z press (N) and a z
stiffness (1/s², the ``K_p,z`` of eq. 2) held for a whole episode, every other action entry at the middle
of its range (the untrained policy's mean), and the contact force read as the mean over the episode's
last second. In contact the map is close to linear, ``F_contact ≈ press − c · k_z + b`` with
``c = Λ_zz · z_offset_m`` (the impedance spring pulls the tool up towards the z reference, which lies
``z_offset_m`` above the surface) and ``b`` the tool's weight and the table's compliance.

A probe may press harder than the agent's action range allows (the press needed to reach the reference
at the untrained stiffness can exceed it): the probe then runs on a copy of the protocol whose
``press_force_n`` range is widened to the press. That changes only how a normalised action maps onto
newtons, never the physics; the untrained mean is always taken from the protocol as given.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coadapt_study.errors import ProtocolError
from coadapt_study.learning.env import CoAdaptEnv
from coadapt_study.learning.human_seam import ScriptedForce
from coadapt_study.protocol.loader import protocol_from_mapping
from coadapt_study.protocol.schema import Protocol

#: The schema's largest press range bound (``learning.actions.press_force_n``), N.
PRESS_LIMIT_N = 1000.0
#: A held action is in contact when the tip touched on at least this share of the last second's ticks
#: (a sliding tip in Tasks 2 and 3 leaves the surface for single ticks: 94-96 % at the reference).
CONTACT_SHARE = 0.8


@dataclass(frozen=True, slots=True)
class HeldContact:
    """What one held action settles to over the episode's last second.

    * ``contact_n``: mean contact force, N (0 where the tool is off the surface);
    * ``contact_share``: share of that second's ticks on which the tip touched the surface;
    * ``spring_n``: mean upward pull of the impedance spring (z of eq. 2's task force), N;
    * ``error_z_m``: mean z position error (reference minus tip), m;
    * ``largest_error_m``: largest norm of the position error after the first second, m, against
      ``error_bound_m`` (``controller.max_position_error_m``, where the spring saturates);
    * ``saturated_ticks``: control ticks with a joint at its torque limit;
    * ``diverged``: the episode ended early on a runaway state.
    """

    press_n: float
    stiffness_z: float
    human_n: float
    contact_n: float
    contact_share: float
    spring_n: float
    error_z_m: float
    largest_error_m: float
    error_bound_m: float
    saturated_ticks: int
    diverged: bool

    @property
    def in_contact(self) -> bool:
        """The tool stayed on the surface (:data:`CONTACT_SHARE` of the last second's ticks or more)."""
        return self.contact_share >= CONTACT_SHARE

    @property
    def spring_gradient_n_per_m(self) -> float:
        """The spring's pull per metre of z error, ``Λ_zz · k_z`` (N/m): how the needed press grows with
        the z offset."""
        return self.spring_n / self.error_z_m if self.error_z_m > 0 else float("nan")


def untrained_mean(protocol: Protocol) -> tuple[float, float]:
    """The untrained policy's mean (press N, k_z 1/s²): the middle of both action ranges."""
    a = protocol.learning.actions
    return 0.5 * (a.press_force_n.low + a.press_force_n.high), 0.5 * (a.stiffness_z.low + a.stiffness_z.high)


def probe_protocol(protocol: Protocol, press_n: float) -> Protocol:
    """``protocol`` with its press range widened to include ``press_n`` (N), for a probe only.

    Raises:
        ProtocolError: ``press_n`` above :data:`PRESS_LIMIT_N`, the schema's bound.
    """
    press = protocol.learning.actions.press_force_n
    if press.low <= press_n <= press.high:
        return protocol
    if press_n > PRESS_LIMIT_N:
        raise ProtocolError(f"a held press of {press_n:.0f} N is above the schema's {PRESS_LIMIT_N:.0f} N")
    data = protocol.model_dump(mode="python")  # validated without a base_dir: the consent text is not read
    data["learning"]["actions"]["press_force_n"] = {
        "low": min(press.low, press_n),
        "high": max(press.high, press_n),
    }
    return protocol_from_mapping(data, source="held-action probe").model_copy(
        update={"study": protocol.study}
    )


def held_contact(
    protocol: Protocol, task: int, press_n: float, stiffness_z: float, human_n: float = 0.0
) -> HeldContact:
    """Run one ``task`` episode holding (``press_n`` N, ``stiffness_z``), plus a constant human press
    ``human_n`` N through the human seam (one tick late, clipped to the press range like any human
    press); the deterministic reset of seed 0."""
    probe = probe_protocol(protocol, press_n)
    env = CoAdaptEnv(task, probe, ScriptedForce(lambda t: human_n) if human_n else None)
    a = np.zeros(env.actions.dim)
    a[env.actions.press_index] = env.actions.normalised_press(press_n)
    k = probe.learning.actions.stiffness_z
    a[-1] = 2.0 * (stiffness_z - k.low) / (k.high - k.low) - 1.0  # k_z is the last entry in every task
    rate = round(probe.learning.agent_rate_hz)
    env.reset(seed=0)
    controller = env.loop.controller
    force, touching, spring, error_z, error_norm = [], [], [], [], []
    saturated, diverged, done = 0, False, False
    while not done:
        *_, terminated, truncated, info = env.step(a)
        force.append(info["f_meas_n"])
        touching.append(bool(info["contact"]))
        spring.append(float(controller.F_tsk[2]))
        error_z.append(float(controller.e[2]))
        error_norm.append(float(np.linalg.norm(controller.e[:3])))
        saturated += int(info["saturated_ticks"])
        diverged = diverged or bool(info["diverged"])
        done = terminated or truncated
    last = slice(max(0, len(force) - rate), None)
    return HeldContact(
        press_n=float(press_n),
        stiffness_z=float(stiffness_z),
        human_n=float(human_n),
        contact_n=float(np.mean(force[last])),
        contact_share=float(np.mean(touching[last])),
        spring_n=float(np.mean(spring[last])),
        error_z_m=float(np.mean(error_z[last])),
        largest_error_m=float(np.max(error_norm[rate:] or error_norm)),
        error_bound_m=float(probe.controller.max_position_error_m),
        saturated_ticks=saturated,
        diverged=diverged,
    )
