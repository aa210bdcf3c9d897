"""Protocol section for learning: agent rate, action ranges, reward (eqs. 8-12), PPO, evaluation.

Units: forces in N, stiffnesses in 1/s^2 (the K_p of eq. 2), times in s, rates in Hz. Every field here
changes what PPO does, so none has a default: a protocol spells each one out.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field, create_model, model_validator

from coadapt_study.protocol.base import Bool, Float, Int, StrictModel
from coadapt_study.reward_terms import REWARD_TERMS, RewardSetting

#: A reward weight: non-negative, at most 1e3 per unit of its loss.
Weight = Annotated[Float, Field(ge=0, le=1e3)]
#: A Huber delta or a scale divisor: positive, at most 1e4 in its unit.
Scale = Annotated[Float, Field(gt=0, le=1e4)]
#: A task number, 1 to 3.
TaskNumber = Annotated[Int, Field(ge=1, le=3)]


class Range(StrictModel):
    """A closed interval [low, high] (|bounds| <= 1e5) that a normalised action in [-1, 1] maps onto."""

    low: Annotated[Float, Field(ge=-1e5, le=1e5)] = Field(
        description="the value of action -1, in the range's unit"
    )
    high: Annotated[Float, Field(ge=-1e5, le=1e5)] = Field(
        description="the value of action +1, in the range's unit"
    )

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

    press_force_n: Range = Field(description="the AI's z press, N along -z, within [0, 1000]")
    stiffness_z: Range = Field(description="K_p along z, 1/s^2, within (0, 1e5]")
    lateral_force_n: Range = Field(description="Task 3: the x and y forces, N, within [-500, 500]")
    stiffness_xy: Range = Field(description="Task 3: K_p along x and y, 1/s^2, within (0, 1e5]")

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


def _bounded(setting: RewardSetting) -> Any:
    """The pydantic type of one term setting: a strict finite float within the table's bounds."""
    low = {"gt" if setting.exclusive_low else "ge": setting.low} if setting.low is not None else {}
    high = {"le": setting.high} if setting.high is not None else {}
    return Annotated[Float, Field(**low, **high, description=setting.description)]


def _term_fields() -> dict[str, Any]:
    """Every term's weight, then every term's further settings, as ``create_model`` fields (table order)."""
    weights = {
        t.config_key: (Annotated[Weight, Field(description=t.weight_description)], ...) for t in REWARD_TERMS
    }
    settings = {s.key: (_bounded(s), ...) for t in REWARD_TERMS for s in t.settings}
    return weights | settings


#: The reward terms' keys under ``learning.reward``, built from the table (:mod:`coadapt_study.reward_terms`).
_RewardTermKeys = create_model("_RewardTermKeys", __base__=StrictModel, **_term_fields())


class RewardConfig(_RewardTermKeys):
    """Eqs. 8-12: each term's weight and settings, then the divergence penalty.

    The terms' keys (their weights ``w_*``, then their settings: Huber deltas in the unit of their quantity,
    the band's midpoint offset and width in N), with their descriptions and bounds, come from the table of
    reward terms (``coadapt_study/reward_terms.py``). Weights are per unit of the Huber loss of their
    quantity (e.g. 1/N^2 for the force term).
    """

    divergence_penalty: Annotated[Float, Field(ge=0, le=1e6)] = Field(
        description="subtracted once when the simulation diverges (the episode is terminated)"
    )


class ObservationScale(StrictModel):
    """Divisors that bring each observation block to order one (see the env's layout table)."""

    position_m: Scale = Field(description="divisor of the position entries, m")
    linear_velocity_m_s: Scale = Field(description="divisor of the linear-velocity entries, m/s")
    angular_velocity_rad_s: Scale = Field(description="divisor of the angular-velocity entries, rad/s")
    force_n: Scale = Field(description="divisor of the force entries, N")
    torque_nm: Scale = Field(description="divisor of the torque entries, N m")
    clip: Annotated[Float, Field(gt=0, le=1e3)] = Field(
        description="every scaled entry is clipped to [-clip, clip] (dimensionless)"
    )
    previous_action: Literal["applied", "ai"] = Field(
        description="the observation's previous-action entry z^-1: 'applied', the superposed (AI + human) "
        "command after the actuation lag (the paper's Fig. 1); 'ai', the AI's own action after the same lag "
        "(equal when no human pushes)"
    )


class PPOConfig(StrictModel):
    """stable-baselines3 PPO hyper-parameters, the same for baseline, co-adaptive and retrain runs.

    ``n_steps`` is not set here: it is the episode length in agent ticks, so there is exactly one
    PPO update per episode (as in the paper's one-update-per-episode protocol).
    """

    learning_rate: Annotated[Float, Field(gt=0, le=1.0)] = Field(description="Adam's step size")
    batch_size: Annotated[Int, Field(ge=8, le=100_000)] = Field(description="minibatch size, agent ticks")
    n_epochs: Annotated[Int, Field(ge=1, le=1000)] = Field(description="passes over each episode's rollout")
    gamma: Annotated[Float, Field(gt=0, le=1)] = Field(description="discount factor per agent tick")
    gae_lambda: Annotated[Float, Field(gt=0, le=1)] = Field(description="GAE lambda")
    clip_range: Annotated[Float, Field(gt=0, le=1.0)] = Field(description="PPO's ratio clip epsilon")
    ent_coef: Annotated[Float, Field(ge=0, le=1.0)] = Field(description="entropy bonus coefficient")
    vf_coef: Annotated[Float, Field(gt=0, le=10.0)] = Field(description="value-loss coefficient")
    max_grad_norm: Annotated[Float, Field(gt=0, le=1e3)] = Field(description="gradient-norm clip")
    log_std_init: Annotated[Float, Field(ge=-10, le=2)] = Field(
        description="initial log of the exploration sd, in units of the action's half-range "
        "(-1: sd 0.37 of the half-range)"
    )
    net_arch: list[Annotated[Int, Field(ge=1, le=4096)]] = Field(
        min_length=1, max_length=8, description="hidden layer widths of the policy and value networks"
    )
    normalize_reward: Bool = Field(
        description="normalise the rewards PPO learns from by the running sd of the discounted return (SB3's "
        "VecNormalize(norm_obs=False, norm_reward=True): the reward scaling of Engstrom et al., 2020), which "
        "sets the critic's target scale; the recorded rewards stay unscaled"
    )


class CoadaptiveConfig(StrictModel):
    """How PPO learns from the superposed action (ppo/algorithm/rules.py).

    ``importance``: the importance rule on a human-moved tick, with ``r0 = pi_old(a~|s) / pi_old(a|s)``:
    ``behaviour``, the sampled action's log-probability is stored (PPO's ratio is the importance ratio of
    the shifted behaviour and starts at ``r0``); ``recomputed``, pi_old evaluated at the executed action
    (every ratio starts at 1, no weight); ``decoupled``, the decoupled objective of Hilton, Cobbe &
    Schulman (2022; GePPO, Queeney et al., 2021): the clip acts on ``pi_theta(a~|s) / pi_old(a~|s)``
    centred at 1 and each tick's term is weighted by ``min(rho_bar, r0)``, detached. The advantages are
    PPO's GAE under every rule.
    """

    importance: Literal["behaviour", "recomputed", "decoupled"] = Field(
        description="importance rule of a human-moved tick: 'behaviour', the sampled action's "
        "log-probability is stored (the density of the behaviour that produced the executed action; "
        "the first ratio is r0 = pi_old(a~)/pi_old(a)); 'recomputed', pi_old at the executed action "
        "(every ratio starts at 1); 'decoupled', Hilton, Cobbe & Schulman (2022)'s decoupled PPO "
        "objective: the clip acts on pi_theta(a~)/pi_old(a~) and each tick's term is weighted by "
        "min(rho_bar, r0), detached"
    )
    rho_bar: Annotated[Float, Field(gt=0, le=1e3)] = Field(
        description="'decoupled': truncation of the behaviour weight min(rho_bar, r0) (dimensionless); "
        "1.0 is the truncation of IMPALA's V-trace (Espeholt et al., 2018, rho_bar = 1)"
    )


class AblationConfig(StrictModel):
    """Settings of the reference arms of ``coadapt compare`` (coadapt_study/arms.py).

    DAPG's weight of the demonstrations, ``lambda0 * lambda1**k`` after k updates, in units of the
    normalised advantage: the authors' released configuration (hand_dapg, ``dapg/examples/dapg.txt``:
    ``lam_0`` 1e-2, ``lam_1`` 0.95, the defaults of mjrl's DAPG being 1.0 and 0.95). DAPG's behaviour
    cloning before the policy-gradient updates: the same file's ``bc_epochs`` 5, ``bc_batch_size`` 32,
    ``bc_learn_rate`` 1e-3 (run by ``dapg/examples/job_script.py`` as mjrl's ``BC`` with the MSE loss).
    """

    dapg_lambda0: Annotated[Float, Field(ge=0, le=1e3)] = Field(
        description="DAPG's initial weight of the demonstrations, in normalised-advantage units"
    )
    dapg_lambda1: Annotated[Float, Field(ge=0, le=1)] = Field(
        description="DAPG's decay of that weight per update"
    )
    dapg_bc_epochs: Annotated[Int, Field(ge=0, le=1000)] = Field(
        description="DAPG's behaviour cloning: passes over the demonstrations so far after each update "
        "(before the next rollout) whose rollout added demonstrations (hand_dapg's bc_epochs, 5; 0: no "
        "behaviour cloning)"
    )
    dapg_bc_batch_size: Annotated[Int, Field(ge=1, le=100_000)] = Field(
        description="DAPG's behaviour cloning: minibatch size, ticks (hand_dapg's bc_batch_size, 32)"
    )
    dapg_bc_learning_rate: Annotated[Float, Field(gt=0, le=1.0)] = Field(
        description="DAPG's behaviour cloning: Adam's step size (hand_dapg's bc_learn_rate, 1e-3)"
    )


class EvaluationConfig(StrictModel):
    """The success criterion (section III): a deterministic autonomous test episode succeeds when the
    force MAE is at most ``success_threshold`` times the mean reference force."""

    success_threshold: Annotated[Float, Field(gt=0, lt=1)] = Field(
        description="success: test-episode force MAE <= this fraction of the mean reference force"
    )
    #: Autonomous runs test after every episode up to ``test_every_episode_until``, then every
    #: ``test_every_episodes`` (and after the last): fine resolution where the human arms are compared.
    test_every_episodes: Annotated[Int, Field(ge=1, le=100_000)] = Field(
        description="autonomous runs test every this many episodes after test_every_episode_until"
    )
    test_every_episode_until: Annotated[Int, Field(ge=0, le=1_000_000)] = Field(
        description="autonomous runs test after every episode up to this one"
    )
    #: The sustained endpoint (:func:`coadapt_study.learning.success.episodes_to_sustained_success`):
    #: the first test of a run of ``sustain_tests + 1`` consecutive passes. The test is deterministic
    #: and the environment seeded, so a test repeated on the same policy repeats its result; what can
    #: undo a pass is the next PPO update. ``k`` further passes mean the success survived ``k`` updates.
    #: The shipped 2 (three consecutive passes) follows the trials-to-criterion convention of learning
    #: research, where a criterion of several consecutive correct trials, three being the common
    #: choice, tells a skill from one lucky trial; on the shipped schedule (a test after every episode
    #: up to episode 100) it costs a run at most 2 episodes past its first pass there. ``0`` is the
    #: first success itself, reported beside it as ``episodes_to_first_success``.
    sustain_tests: Annotated[Int, Field(ge=0, le=1_000)] = Field(
        description="sustained success: the first test of a run of sustain_tests + 1 consecutive passing "
        "tests; an arm run trains on after its first pass until then or its cap (0: the first pass). "
        "2 = three consecutive passes, the trials-to-criterion convention (several consecutive correct "
        "trials, commonly three); at most 2 extra episodes on the every-episode test schedule"
    )


class BaselineConfig(StrictModel):
    """The PPO-only comparison runs."""

    episodes: dict[TaskNumber, Annotated[Int, Field(ge=1, le=1_000_000)]] = Field(
        description="episodes of a PPO-only run, per task number (keys 1, 2, 3)",
        json_schema_extra={"propertyNames": {"pattern": "^[123]$"}},
    )
    seeds: list[Annotated[Int, Field(ge=0, le=2**31 - 1)]] = Field(
        min_length=1, description="seeds of the PPO-only runs (at least 5 for a median and IQR)"
    )


class LearningConfig(StrictModel):
    """Everything the agent's learning depends on."""

    agent_rate_hz: Annotated[Float, Field(ge=1, le=500)] = Field(
        description="agent tick rate, Hz (1 to 500: at least 2 control ticks at 1 kHz); "
        "1/timestep_s must be a whole multiple of it"
    )
    actions: ActionConfig = Field(description="physical ranges of the normalised actions")
    reward: RewardConfig = Field(description="reward terms (eqs. 8-12)")
    observation: ObservationScale = Field(description="divisors of the observation blocks")
    ppo: PPOConfig = Field(description="stable-baselines3 PPO hyper-parameters")
    coadaptive: CoadaptiveConfig = Field(description="what PPO learns from a human-moved tick")
    ablations: AblationConfig = Field(description="settings of the reference arms of coadapt compare")
    evaluation: EvaluationConfig = Field(description="the success criterion and the test schedule")
    baseline: BaselineConfig = Field(description="the PPO-only comparison runs")
    reset_noise_m: Annotated[Float, Field(ge=0, le=0.02)] = Field(
        description="uniform x-y jitter of the start point at every reset, m"
    )
    command_filter_s: Annotated[Float, Field(ge=0, le=2)] = Field(
        description="time constant of the first-order lag of the superposed (AI + human) force and "
        "stiffness command (the actuation bandwidth), s; 0 disables it"
    )

    @property
    def tick_s(self) -> float:
        """The agent tick, s (1 / ``agent_rate_hz``): the one name of this period everywhere."""
        return 1.0 / self.agent_rate_hz
