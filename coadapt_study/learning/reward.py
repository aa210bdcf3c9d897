"""The reward of eqs. 8-12 as named terms.

``r = r_force + r_position + r_force_rate + r_velocity + r_band`` with

- eq. 8  ``r_force = -w1 L_d1(F_ref - F_z)``      (contact force error, N)
- eq. 9  ``r_position = -w2 L_d2(z_ref - z)``     (tool z error, m)
- eq. 10 ``r_force_rate = -w3 L_d3(dF_z/dt)``     (force rate over one agent tick, N/s)
- eq. 11 ``r_velocity = -w4 L_d4(z_dot)``         (tool z velocity, m/s)
- eq. 12 ``r_band = w5 exp(-(F_z - mu)^2 / (2 sigma^2))`` with ``mu = F_ref + offset``

``L_d`` is the Huber loss (quadratic within ``d``, linear beyond). The paper writes the penalties with
positive signs and leaves the weights' signs implicit; here weights are positive and penalties carry
the minus sign. The Gaussian is unnormalised (peak ``w5``), which keeps the term's scale independent
of ``sigma``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from coadapt_study.protocol.learning import RewardConfig


class RewardTerms(NamedTuple):
    """The five terms of one agent tick (each already weighted)."""

    r_force: float
    r_position: float
    r_force_rate: float
    r_velocity: float
    r_band: float

    @property
    def total(self) -> float:
        """Sum of the terms."""
        return self.r_force + self.r_position + self.r_force_rate + self.r_velocity + self.r_band


def huber(x: float, delta: float) -> float:
    """Huber loss: 0.5 x^2 for |x| <= delta, else delta (|x| - delta/2)."""
    a = abs(x)
    return 0.5 * a * a if a <= delta else delta * (a - 0.5 * delta)


class RewardFunction:
    """Eqs. 8-12 with the protocol's weights, deltas and band."""

    def __init__(self, cfg: RewardConfig) -> None:
        self.cfg = cfg

    def terms(
        self,
        f_ref_n: float,
        f_meas_n: float,
        z_ref_m: float,
        z_m: float,
        force_rate_n_s: float,
        z_dot_m_s: float,
    ) -> RewardTerms:
        """The five weighted terms for one tick's quantities (units as in the module docstring)."""
        c = self.cfg
        mu = f_ref_n + c.band_mu_offset_n
        return RewardTerms(
            r_force=-c.w_force * huber(f_ref_n - f_meas_n, c.delta_force_n),
            r_position=-c.w_position * huber(z_ref_m - z_m, c.delta_position_m),
            r_force_rate=-c.w_force_rate * huber(force_rate_n_s, c.delta_force_rate_n_s),
            r_velocity=-c.w_velocity * huber(z_dot_m_s, c.delta_velocity_m_s),
            r_band=c.w_band * math.exp(-((f_meas_n - mu) ** 2) / (2.0 * c.band_sigma_n**2)),
        )
