"""Protocol section for learning: agent rate, action ranges, reward (eqs. 8-12), PPO, evaluation.

Units: forces in N, stiffnesses in 1/s^2 (the K_p of eq. 2), times in s, rates in Hz.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, model_validator

from coadapt_study.protocol.base import StrictModel

PositiveFloat = Annotated[float, Field(gt=0)]
NonNegFloat = Annotated[float, Field(ge=0)]


class Range(StrictModel):
    """A closed interval [low, high] that a normalised action in [-1, 1] maps onto linearly."""

    low: float
    high: float

    @model_validator(mode="after")
    def _ordered(self) -> Range:
        if not self.high > self.low:
            raise ValueError(f"high ({self.high}) must be greater than low ({self.low})")
        return self


class ActionConfig(StrictModel):
    """Physical ranges of the agent's actions.

    Tasks 1-2: ``[z press force, z stiffness]``. Task 3: ``[x force, y force, z press force,
    x stiffness, y stiffness, z stiffness]``. ``press_force_n`` is the downward press (N, along -z).
    """

    press_force_n: Range = Range(low=0.0, high=300.0)
    stiffness_z: Range = Range(low=50.0, high=150.0)
    lateral_force_n: Range = Range(low=-50.0, high=50.0)
    stiffness_xy: Range = Range(low=500.0, high=3000.0)


class RewardConfig(StrictModel):
    """Eqs. 8-12. Penalties ``-w_i L_delta_i(x)`` (Huber), the band term ``+w5 exp(-(F-mu)^2/(2 s^2))``.

    ``delta_force_n`` (N), ``delta_position_m`` (m), ``delta_force_rate_n_s`` (N/s), ``delta_velocity_m_s``
    (m/s). Weights are per unit of the Huber loss of that quantity (e.g. 1/N^2 for the force term).
    The band's midpoint ``mu`` is the reference force (``band_mu_offset_n`` shifts it) and ``band_sigma_n``
    its width (N).
    """

    w_force: NonNegFloat = 0.01
    w_position: NonNegFloat = 1.0
    w_force_rate: NonNegFloat = 2e-5
    w_velocity: NonNegFloat = 10.0
    w_band: NonNegFloat = 1.0
    delta_force_n: PositiveFloat = 5.0
    delta_position_m: PositiveFloat = 0.01
    delta_force_rate_n_s: PositiveFloat = 50.0
    delta_velocity_m_s: PositiveFloat = 0.05
    band_mu_offset_n: float = 0.0
    band_sigma_n: PositiveFloat = 6.0
    divergence_penalty: NonNegFloat = 100.0  # subtracted once when the simulation diverges (terminated)


class ObservationScale(StrictModel):
    """Divisors that bring each observation block to order one (see the env's layout table)."""

    position_m: PositiveFloat = 0.1
    linear_velocity_m_s: PositiveFloat = 0.5
    angular_velocity_rad_s: PositiveFloat = 2.0
    force_n: PositiveFloat = 100.0
    torque_nm: PositiveFloat = 10.0
    clip: PositiveFloat = 10.0  # every entry is clipped to [-clip, clip]


class PPOConfig(StrictModel):
    """stable-baselines3 PPO hyper-parameters, the same for baseline, co-adaptive and retrain runs.

    ``n_steps`` is not set here: it is the episode length in agent ticks, so there is exactly one
    PPO update per episode (as in the paper's one-update-per-episode protocol).
    """

    learning_rate: PositiveFloat = 3e-4
    batch_size: Annotated[int, Field(ge=8)] = 50
    n_epochs: Annotated[int, Field(ge=1)] = 10
    gamma: Annotated[float, Field(gt=0, le=1)] = 0.99
    gae_lambda: Annotated[float, Field(gt=0, le=1)] = 0.95
    clip_range: PositiveFloat = 0.2
    ent_coef: NonNegFloat = 0.0
    vf_coef: PositiveFloat = 0.5
    max_grad_norm: PositiveFloat = 0.5
    log_std_init: float = -1.0  # initial exploration sd exp(-1) = 0.37 of the half-range (~55 N)
    net_arch: list[Annotated[int, Field(ge=1)]] = Field(default_factory=lambda: [64, 64])


class EvaluationConfig(StrictModel):
    """The success criterion (section III): a deterministic autonomous test episode succeeds when the
    force MAE is at most ``success_threshold`` times the mean reference force."""

    success_threshold: Annotated[float, Field(gt=0, lt=1)] = 0.12
    #: Autonomous runs test after every episode up to ``test_every_episode_until``, then every
    #: ``test_every_episodes`` (and after the last): fine resolution where the human arms are compared.
    test_every_episodes: Annotated[int, Field(ge=1)] = 5
    test_every_episode_until: Annotated[int, Field(ge=0)] = 100


class BaselineConfig(StrictModel):
    """The PPO-only comparison runs."""

    episodes: dict[int, Annotated[int, Field(ge=1)]] = Field(default_factory=lambda: {1: 600, 2: 700, 3: 400})
    seeds: list[int] = Field(default_factory=lambda: [0, 1, 2, 3, 4], min_length=1)


class LearningConfig(StrictModel):
    """Everything the agent's learning depends on."""

    agent_rate_hz: Annotated[float, Field(gt=0, le=500)] = 50.0
    actions: ActionConfig = ActionConfig()
    reward: RewardConfig = RewardConfig()
    observation: ObservationScale = ObservationScale()
    ppo: PPOConfig = PPOConfig()
    evaluation: EvaluationConfig = EvaluationConfig()
    baseline: BaselineConfig = BaselineConfig()
    reset_noise_m: Annotated[float, Field(ge=0, le=0.02)] = 0.0  # uniform x-y jitter of the start, m
    #: First-order lag (time constant, s) of the commanded forces and stiffnesses: the actuation
    #: bandwidth. It acts on the superposed (AI + human) command; 0 disables it.
    command_filter_s: Annotated[float, Field(ge=0, le=2)] = 0.1
