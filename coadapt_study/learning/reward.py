"""The reward of eqs. 8-12 as named terms: each term of the table of :mod:`coadapt_study.reward_terms`
computed by one function here.

``r = r_force + r_position + r_force_rate + r_velocity + r_band`` (the table's terms, summed in its
order); what each term is, its equation, unit and protocol keys are in the table. A term's function
takes the protocol's reward section and the tick's quantities (:class:`TickQuantities`) and returns the
weighted term; :func:`term` registers it under the table row's name. ``L_d`` is the Huber loss
(:func:`huber`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import reduce
from operator import add
from typing import NamedTuple

from coadapt_study.protocol.learning import RewardConfig
from coadapt_study.reward_terms import TERM_NAMES


class TickQuantities(NamedTuple):
    """What one agent tick's reward is computed from (world frame, +z up)."""

    f_ref_n: float  # reference contact force, N
    f_meas_n: float  # measured contact normal force F_z, N
    z_ref_m: float  # reference tool z, m
    z_m: float  # tool z, m
    force_rate_n_s: float  # dF_z/dt over one agent tick, N/s
    z_dot_m_s: float  # tool z velocity, m/s


class RewardTerms(NamedTuple("_TermValues", [(name, float) for name in TERM_NAMES])):
    """The terms of one agent tick (each already weighted), one field per row of the table, in its order."""

    __slots__ = ()

    @property
    def total(self) -> float:
        """Sum of the terms, added in the table's order."""
        return reduce(add, self)


TermFunction = Callable[[RewardConfig, TickQuantities], float]
#: The computation of each term, by the table row's name.
TERM_FUNCTIONS: dict[str, TermFunction] = {}


def term(name: str) -> Callable[[TermFunction], TermFunction]:
    """Register the decorated function as the computation of the table's term ``name``."""

    def register(fn: TermFunction) -> TermFunction:
        if name not in TERM_NAMES:
            raise KeyError(f"{name!r} is not a row of the reward-term table ({', '.join(TERM_NAMES)})")
        TERM_FUNCTIONS[name] = fn
        return fn

    return register


def huber(x: float, delta: float) -> float:
    """Huber loss: 0.5 x^2 for |x| <= delta, else delta (|x| - delta/2)."""
    a = abs(x)
    return 0.5 * a * a if a <= delta else delta * (a - 0.5 * delta)


@term("r_force")
def _force(c: RewardConfig, q: TickQuantities) -> float:
    return -c.w_force * huber(q.f_ref_n - q.f_meas_n, c.delta_force_n)


@term("r_position")
def _position(c: RewardConfig, q: TickQuantities) -> float:
    return -c.w_position * huber(q.z_ref_m - q.z_m, c.delta_position_m)


@term("r_force_rate")
def _force_rate(c: RewardConfig, q: TickQuantities) -> float:
    return -c.w_force_rate * huber(q.force_rate_n_s, c.delta_force_rate_n_s)


@term("r_velocity")
def _velocity(c: RewardConfig, q: TickQuantities) -> float:
    return -c.w_velocity * huber(q.z_dot_m_s, c.delta_velocity_m_s)


@term("r_band")
def _band(c: RewardConfig, q: TickQuantities) -> float:
    mu = q.f_ref_n + c.band_mu_offset_n
    return c.w_band * math.exp(-((q.f_meas_n - mu) ** 2) / (2.0 * c.band_sigma_n**2))


class RewardFunction:
    """The table's terms with the protocol's weights and settings."""

    def __init__(self, cfg: RewardConfig) -> None:
        missing = [name for name in TERM_NAMES if name not in TERM_FUNCTIONS]
        if missing:
            raise KeyError(f"reward terms without a computation in learning/reward.py: {', '.join(missing)}")
        self.cfg = cfg
        self._functions = tuple(TERM_FUNCTIONS[name] for name in TERM_NAMES)

    def terms(
        self,
        f_ref_n: float,
        f_meas_n: float,
        z_ref_m: float,
        z_m: float,
        force_rate_n_s: float,
        z_dot_m_s: float,
    ) -> RewardTerms:
        """The weighted terms for one tick's quantities (units as in :class:`TickQuantities`)."""
        q = TickQuantities(f_ref_n, f_meas_n, z_ref_m, z_m, force_rate_n_s, z_dot_m_s)
        return RewardTerms(*(fn(self.cfg, q) for fn in self._functions))
