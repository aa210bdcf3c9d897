"""Protocol section for learning: agent rate, action ranges, reward (eqs. 8-12), PPO, evaluation.

Units: forces in N, stiffnesses in 1/s^2 (the K_p of eq. 2), times in s, rates in Hz.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from coadapt_study.protocol.base import StrictModel

#: A reward weight: non-negative, at most 1e3 per unit of its loss.
Weight = Annotated[float, Field(ge=0, le=1e3)]
#: A Huber delta or a scale divisor: positive, at most 1e4 in its unit.
Scale = Annotated[float, Field(gt=0, le=1e4)]


class Range(StrictModel):
    """A closed interval [low, high] (|bounds| <= 1e5) that a normalised action in [-1, 1] maps onto."""

    low: Annotated[float, Field(ge=-1e5, le=1e5)]
    high: Annotated[float, Field(ge=-1e5, le=1e5)]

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

    @model_validator(mode="after")
    def _physical(self) -> ActionConfig:
        # press forces: a press magnitude (>= 0) at most 1000 N, far beyond what the Panda's joints hold;
        # stiffnesses: positive (a K_p <= 0 is no spring); lateral forces: |F| <= 500 N.
        checks = (
            ("press_force_n", self.press_force_n, 0.0, 1000.0),
            ("stiffness_z", self.stiffness_z, 1e-6, 1e5),
            ("lateral_force_n", self.lateral_force_n, -500.0, 500.0),
            ("stiffness_xy", self.stiffness_xy, 1e-6, 1e5),
        )
        for name, r, lo, hi in checks:
            if r.low < lo or r.high > hi:
                raise ValueError(f"{name}: [{r.low}, {r.high}] must lie within [{lo:g}, {hi:g}]")
        return self


class RewardConfig(StrictModel):
    """Eqs. 8-12. Penalties ``-w_i L_delta_i(x)`` (Huber), the band term ``+w5 exp(-(F-mu)^2/(2 s^2))``.

    ``delta_force_n`` (N), ``delta_position_m`` (m), ``delta_force_rate_n_s`` (N/s), ``delta_velocity_m_s``
    (m/s). Weights are per unit of the Huber loss of that quantity (e.g. 1/N^2 for the force term).
    The band's midpoint ``mu`` is the reference force (``band_mu_offset_n`` shifts it) and ``band_sigma_n``
    its width (N).
    """

    w_force: Weight = 0.01
    w_position: Weight = 1.0
    w_force_rate: Weight = 2e-5
    w_velocity: Weight = 10.0
    w_band: Weight = 1.0
    delta_force_n: Scale = 5.0
    delta_position_m: Annotated[float, Field(gt=0, le=1.0)] = 0.01
    delta_force_rate_n_s: Scale = 50.0
    delta_velocity_m_s: Annotated[float, Field(gt=0, le=10.0)] = 0.05
    band_mu_offset_n: Annotated[float, Field(ge=-500, le=500)] = 0.0
    band_sigma_n: Annotated[float, Field(gt=0, le=500)] = 6.0
    divergence_penalty: Annotated[float, Field(ge=0, le=1e6)] = (
        100.0  # subtracted once when the simulation diverges (terminated)
    )


class ObservationScale(StrictModel):
    """Divisors that bring each observation block to order one (see the env's layout table)."""

    position_m: Scale = 0.1
    linear_velocity_m_s: Scale = 0.5
    angular_velocity_rad_s: Scale = 2.0
    force_n: Scale = 100.0
    torque_nm: Scale = 10.0
    clip: Annotated[float, Field(gt=0, le=1e3)] = 10.0  # every entry is clipped to [-clip, clip]
    #: The observation's previous-action entry z^-1 (learning/observation.py): ``applied``, the superposed
    #: (AI + human) command after the actuation lag (the paper's Fig. 1); ``ai``, the AI's own action after
    #: the same lag (the applied command without the human's share). Equal when no human pushes.
    previous_action: Literal["applied", "ai"] = "applied"


class PPOConfig(StrictModel):
    """stable-baselines3 PPO hyper-parameters, the same for baseline, co-adaptive and retrain runs.

    ``n_steps`` is not set here: it is the episode length in agent ticks, so there is exactly one
    PPO update per episode (as in the paper's one-update-per-episode protocol).
    """

    learning_rate: Annotated[float, Field(gt=0, le=1.0)] = 3e-4
    batch_size: Annotated[int, Field(ge=8, le=100_000)] = 50
    n_epochs: Annotated[int, Field(ge=1, le=1000)] = 10
    gamma: Annotated[float, Field(gt=0, le=1)] = 0.99
    gae_lambda: Annotated[float, Field(gt=0, le=1)] = 0.95
    clip_range: Annotated[float, Field(gt=0, le=1.0)] = 0.2
    ent_coef: Annotated[float, Field(ge=0, le=1.0)] = 0.0
    vf_coef: Annotated[float, Field(gt=0, le=10.0)] = 0.5
    max_grad_norm: Annotated[float, Field(gt=0, le=1e3)] = 0.5
    #: initial exploration sd exp(-1) = 0.37 of the half-range (~55 N); exp(-10)..exp(2) = 4.5e-5..7.4
    log_std_init: Annotated[float, Field(ge=-10, le=2)] = -1.0
    net_arch: list[Annotated[int, Field(ge=1, le=4096)]] = Field(
        default_factory=lambda: [64, 64], min_length=1, max_length=8
    )
    #: Normalise the rewards PPO learns from by the running sd of the discounted return (SB3's
    #: ``VecNormalize(norm_obs=False, norm_reward=True)``: the reward scaling of Engstrom et al., 2020),
    #: which sets the critic's target scale; the recorded rewards stay unscaled.
    normalize_reward: bool = False


class CoadaptiveConfig(StrictModel):
    """How PPO learns from the superposed action (ppo/algorithm.py).

    ``importance``: the log-probability stored with an executed action on a human-moved tick:
    ``behaviour``, that of the action the policy sampled (the density of the behaviour that produced the
    executed action); ``recomputed``, pi_old evaluated at the executed action (every ratio starts at 1).
    """

    importance: Literal["behaviour", "recomputed"] = "behaviour"


class AblationConfig(StrictModel):
    """Settings of the reference arms of ``coadapt compare`` (simulate/arm_specs.py).

    DAPG's weight of the demonstrations, ``lambda0 * lambda1**k`` after k updates, in units of the
    normalised advantage: the authors' released configuration (hand_dapg, ``dapg/examples/dapg.txt``:
    ``lam_0`` 1e-2, ``lam_1`` 0.95, the defaults of mjrl's DAPG being 1.0 and 0.95).
    """

    dapg_lambda0: Annotated[float, Field(ge=0, le=1e3)] = 0.01
    dapg_lambda1: Annotated[float, Field(ge=0, le=1)] = 0.95


class EvaluationConfig(StrictModel):
    """The success criterion (section III): a deterministic autonomous test episode succeeds when the
    force MAE is at most ``success_threshold`` times the mean reference force."""

    success_threshold: Annotated[float, Field(gt=0, lt=1)] = 0.12
    #: Autonomous runs test after every episode up to ``test_every_episode_until``, then every
    #: ``test_every_episodes`` (and after the last): fine resolution where the human arms are compared.
    test_every_episodes: Annotated[int, Field(ge=1, le=100_000)] = 5
    test_every_episode_until: Annotated[int, Field(ge=0, le=1_000_000)] = 100


class BaselineConfig(StrictModel):
    """The PPO-only comparison runs."""

    episodes: dict[Literal[1, 2, 3], Annotated[int, Field(ge=1, le=1_000_000)]] = Field(
        default_factory=lambda: {1: 600, 2: 700, 3: 400}
    )
    seeds: list[Annotated[int, Field(ge=0, le=2**31 - 1)]] = Field(
        default_factory=lambda: [0, 1, 2, 3, 4], min_length=1
    )


class LearningConfig(StrictModel):
    """Everything the agent's learning depends on."""

    #: at least 1 Hz (an episode of a few seconds needs ticks); at most 500 Hz (2 control ticks at 1 kHz)
    agent_rate_hz: Annotated[float, Field(ge=1, le=500)] = 50.0
    actions: ActionConfig = ActionConfig()
    reward: RewardConfig = RewardConfig()
    observation: ObservationScale = ObservationScale()
    ppo: PPOConfig = PPOConfig()
    coadaptive: CoadaptiveConfig = CoadaptiveConfig()
    ablations: AblationConfig = AblationConfig()
    evaluation: EvaluationConfig = EvaluationConfig()
    baseline: BaselineConfig = BaselineConfig()
    reset_noise_m: Annotated[float, Field(ge=0, le=0.02)] = 0.0  # uniform x-y jitter of the start, m
    #: First-order lag (time constant, s) of the commanded forces and stiffnesses: the actuation
    #: bandwidth. It acts on the superposed (AI + human) command; 0 disables it.
    command_filter_s: Annotated[float, Field(ge=0, le=2)] = 0.1

    @property
    def tick_s(self) -> float:
        """The agent tick, s (1 / ``agent_rate_hz``): the one name of this period everywhere."""
        return 1.0 / self.agent_rate_hz
