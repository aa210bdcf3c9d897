"""The reward's vocabulary: one row per term of eqs. 8-12, and everything said about it.

Each :class:`RewardTerm` gives a term's name (its key in the env's ``info``, its column in the steps,
episode and run files), its equation, the text of its columns, its unit, its protocol keys under
``learning.reward`` (the weight and any further settings, with their descriptions and bounds) and the
weight the fake cohort gives it. Everything else derives from this table: ``learning/reward.py``'s
``RewardTerms`` (one field per row, in this order), the columns of ``recording/records.py``'s
``StepRecord``, ``EpisodeRecord`` and the run curves, the fields and descriptions of
``protocol/learning.py``'s ``RewardConfig`` (and so the protocol's JSON Schema), and the fake cohort's
reward columns (``testing/fake_cohort.py``).

Adding a term is: a row here, its computation in ``learning/reward.py`` (a function registered under
the row's name), and its keys in the shipped protocols (``protocols/coadaptation.yaml`` and
``coadaptation-easy.yaml``; the package's ``data/protocols`` is a link to that folder) and their JSON
Schema (``coadapt protocol schema > protocols/coadaptation.schema.json``). The order of the rows is the
recorded files' column order, so a new row goes at the end.

The module is pure data and imports nothing of the package (layer 0), so that ``protocol/``,
``recording/``, ``learning/`` and the fake cohort all read it without an upward import.

Signs: the paper writes the penalties with positive signs and leaves the weights' signs implicit; here
weights are positive and penalties carry the minus sign. ``L_d`` is the Huber loss (quadratic within
``d``, linear beyond). The band Gaussian is unnormalised (peak ``w5``), which keeps its scale
independent of ``sigma``.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class RewardSetting:
    """One protocol key of a term under ``learning.reward``: its name, what it is (with its unit; the
    protocol's own comments say where its value comes from) and its bounds in that unit (``None``:
    unbounded on that side; ``exclusive_low``: the lower bound itself is refused). A whole bound is
    written as an int, which the JSON Schema then shows as one."""

    key: str
    description: str
    low: float | None
    high: float | None
    exclusive_low: bool = False


@dataclass(frozen=True, slots=True)
class RewardTerm:
    """One term of the reward.

    Attributes:
        name: the term's key in the env's ``info`` and its column in the recorded files.
        equation: the paper's equation number and the term as computed here.
        description: the text of its column (a steps file's; the episode and run files add how it was
            aggregated).
        unit: the unit of its value ('1': reward per tick, dimensionless).
        config_key: the key of its weight under ``learning.reward``.
        weight_description: what the weight is, per unit of which loss.
        settings: the term's further keys under ``learning.reward`` (Huber deltas, the band's midpoint
            and width), in the protocol's order.
        fake_weight: the fake cohort's share of the mean tick reward given to this term in a run's
            learning curve (an invented number, shaped like a learning run's; signs as the term's).
    """

    name: str
    equation: str
    description: str
    unit: str
    config_key: str
    weight_description: str
    settings: tuple[RewardSetting, ...]
    fake_weight: float


#: A weight's bounds: non-negative, at most 1e3 per unit of its loss.
WEIGHT_LOW, WEIGHT_HIGH = 0.0, 1e3
#: A Huber delta's bounds in its unit when nothing tighter is known: positive, at most 1e4.
SCALE_HIGH = 1e4

#: The terms of eqs. 8-12, in the recorded files' column order.
REWARD_TERMS: tuple[RewardTerm, ...] = (
    RewardTerm(
        name="r_force",
        equation="eq. 8: r_force = -w1 L_d1(F_ref - F_z)",
        description="force-tracking reward term (eq. 8, weighted)",
        unit="1",
        config_key="w_force",
        weight_description="eq. 8 weight, per N^2 of Huber loss of F_ref - F_z",
        settings=(RewardSetting("delta_force_n", "Huber delta of the force term, N", 0, SCALE_HIGH, True),),
        fake_weight=0.6,
    ),
    RewardTerm(
        name="r_position",
        equation="eq. 9: r_position = -w2 L_d2(z_ref - z)",
        description="position reward term (eq. 9)",
        unit="1",
        config_key="w_position",
        weight_description="eq. 9 weight, per m^2 of Huber loss of z_ref - z",
        settings=(RewardSetting("delta_position_m", "Huber delta of the position term, m", 0, 1.0, True),),
        fake_weight=-0.01,
    ),
    RewardTerm(
        name="r_force_rate",
        equation="eq. 10: r_force_rate = -w3 L_d3(dF_z/dt), dF_z/dt over one agent tick",
        description="force-rate penalty term (eq. 10)",
        unit="1",
        config_key="w_force_rate",
        weight_description="eq. 10 weight, per (N/s)^2 of Huber loss of dF_z/dt",
        settings=(
            RewardSetting(
                "delta_force_rate_n_s", "Huber delta of the force-rate term, N/s", 0, SCALE_HIGH, True
            ),
        ),
        fake_weight=-0.02,
    ),
    RewardTerm(
        name="r_velocity",
        equation="eq. 11: r_velocity = -w4 L_d4(z_dot)",
        description="velocity penalty term (eq. 11)",
        unit="1",
        config_key="w_velocity",
        weight_description="eq. 11 weight, per (m/s)^2 of Huber loss of z velocity",
        settings=(
            RewardSetting("delta_velocity_m_s", "Huber delta of the velocity term, m/s", 0, 10.0, True),
        ),
        fake_weight=-0.03,
    ),
    RewardTerm(
        name="r_band",
        equation="eq. 12: r_band = w5 exp(-(F_z - mu)^2 / (2 sigma^2)), mu = F_ref + offset",
        description="force-band reward term (eq. 12)",
        unit="1",
        config_key="w_band",
        weight_description="eq. 12: peak of the force-band Gaussian (reward per tick)",
        settings=(
            RewardSetting("band_mu_offset_n", "the band's midpoint mu = F_ref + offset, N", -500, 500),
            RewardSetting("band_sigma_n", "the band's width sigma, N", 0, 500, True),
        ),
        fake_weight=0.4,
    ),
)

#: The terms' names in column order.
TERM_NAMES: tuple[str, ...] = tuple(t.name for t in REWARD_TERMS)


def reward_term(name: str) -> RewardTerm:
    """The row of the term ``name`` (KeyError naming it if there is none)."""
    for term in REWARD_TERMS:
        if term.name == name:
            return term
    raise KeyError(f"no reward term {name!r} (terms: {', '.join(TERM_NAMES)})")
