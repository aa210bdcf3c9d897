"""``CoAdaptEnv``: the gymnasium environment over plant + controller + task reference.

One ``step`` is one agent tick (``agent_rate_hz``, 50 Hz by default) of ``substeps`` control ticks
(the physics rate, 1 kHz). The action is normalised to [-1, 1] (see :mod:`.actions`), the observation
is laid out in :mod:`.observation`, the reward is eqs. 8-12 (:mod:`.reward`). An optional human
force source adds the participant's press to the z force with a unit delay
(``F_cmd^z = F_tsk^z + F_AI^z + F_human``; see :mod:`.human_seam`).

The superposed command (AI + human, in the normalised action space) passes a first-order lag of time
constant ``command_filter_s`` (the actuation bandwidth, 0.1 s by default) before it reaches the
controller: without it, PPO's per-tick Gaussian exploration makes the commanded force jump by tens of
newtons every 20 ms, the tool bounces off the surface, and the rumble a participant feels is noise.
The filtered (applied) command is the observation's "previous action" entry, which keeps the state
Markov (``learning.observation.previous_action: ai`` puts the AI's own action after the same lag there
instead, so the policy is not conditioned on the human's share). ``info["f_press_n"]``,
``stiffness_{x,y,z}``, ``f_ai_x_n``/``f_ai_y_n`` are the applied values; ``f_ai_n`` and ``f_human_n``
the raw AI and (delayed) human presses that were superposed.

Episodes last the task's ``duration_s``: ``truncated`` becomes True at the last tick; ``terminated``
only when the simulation diverges (the episode cannot continue; ``divergence_penalty`` is subtracted).
Seeded resets are reproducible bit for bit.

``info`` of every step carries each per-tick field of the recorded steps file under its record name
(:data:`~coadapt_study.recording.records.TICK_FIELDS`: ``action_ai``, ``f_human_n``, ``action_exec``,
``stiffness_z``, ``tool_x_m`` ...; the human channel adds ``rumble`` and ``dominance_running``), so an
episode trace copies them without renaming, plus ``z_ref_m``, ``saturated_ticks``, ``diverged`` and
``action_shift``, the human's press in normalised action units before the bound clips the superposition
(:mod:`~coadapt_study.learning.actions`; see :data:`INFO_KEYS`). ``obs`` is the observation the action
was chosen on (a copy); ``q`` (rad) and ``qd`` (rad/s) are the joint state at the end of the tick.
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import mujoco
import numpy as np

from coadapt_study.errors import SimulationDivergedError
from coadapt_study.learning.actions import ActionMap
from coadapt_study.learning.human_seam import HumanForceSource
from coadapt_study.learning.observation_builder import ObservationBuilder
from coadapt_study.learning.reward import RewardFunction
from coadapt_study.loop import ControlLoop, LoopStats
from coadapt_study.protocol.loader import shipped_protocol
from coadapt_study.protocol.schema import Protocol
from coadapt_study.recording.records import CHANNEL_DEFAULTS, TICK_FIELDS

#: Keys of every step's ``info`` (besides gymnasium's own): the record's tick fields (but the channel's
#: rumble and dominance) and the env's own diagnostics.
INFO_KEYS: tuple[str, ...] = (
    *(name for name in TICK_FIELDS if name not in CHANNEL_DEFAULTS),
    "z_ref_m",
    "saturated_ticks",
    "diverged",
    "action_shift",
)


class CoAdaptEnv(gym.Env):
    """The co-adaptation task as a gymnasium env (``coadapt/Task{1,2,3}-v0``)."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(
        self,
        task: int = 1,
        protocol: Protocol | None = None,
        human: HumanForceSource | None = None,
        render_mode: str | None = None,
        loop: ControlLoop | None = None,
    ) -> None:
        """``loop``: share an existing control loop (one plant for a whole session, e.g. for one
        display window); by default the env builds its own."""
        super().__init__()
        self.protocol = protocol if protocol is not None else shipped_protocol()
        self.task = task
        self.task_cfg = self.protocol.tasks.get(task)
        lc = self.protocol.learning
        self.loop = loop if loop is not None else ControlLoop(self.protocol)
        self.tick_s = lc.tick_s
        self.substeps = self.protocol.physics_steps_per_tick
        self.episode_steps = round(self.task_cfg.duration_s / self.tick_s)
        st = self.protocol.controller.stiffness
        self.actions = ActionMap(task, lc.actions, self.protocol.tasks, (st.x, st.y))
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(self.actions.dim,), dtype=np.float32)
        start = np.array([*self.task_cfg.start_xy_m, self.loop.plant.touch_height_m])
        self.obs_builder = ObservationBuilder(
            lc.observation, self.actions.dim, np.array(self.protocol.robot.torque_limits_nm), start
        )
        clip = lc.observation.clip
        self.observation_space = gym.spaces.Box(-clip, clip, shape=(self.obs_builder.dim,), dtype=np.float32)
        self.reward_fn = RewardFunction(lc.reward)
        self.human = human
        self.render_mode = render_mode
        self._renderer = None
        self._step = 0
        self._prev_action = np.zeros(self.actions.dim)
        self._human_next = 0.0
        self._f_prev = 0.0
        self._F_ext = np.zeros(6)
        self._applied = np.zeros(self.actions.dim)
        self._applied_ai = np.zeros(self.actions.dim)
        self._ai_only = lc.observation.previous_action == "ai"
        self._obs_prev = np.zeros(self.obs_builder.dim, dtype=np.float32)
        tau_f = lc.command_filter_s
        self._alpha = 1.0 if tau_f <= 0.0 else 1.0 - float(np.exp(-self.tick_s / tau_f))

    # -- gymnasium API -----------------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict]:
        """Start an episode: arm at rest with the tip touching the surface at the task's start."""
        super().reset(seed=seed)
        noise = self.protocol.learning.reset_noise_m
        offset = (0.0, 0.0)
        if noise > 0.0:
            dx, dy = self.np_random.uniform(-noise, noise, size=2)
            offset = (float(dx), float(dy))
        self.loop.reset(self.task, start_offset_xy_m=offset)
        self._step = 0
        self._prev_action[:] = 0.0
        self._human_next = 0.0
        self._f_prev = 0.0
        if self.human is not None:
            self.human.reset()
        state = self.loop.plant.state()
        ref = self.loop.trajectory.sample(0.0)
        obs = self.obs_builder.build(
            state.tip_pos,
            state.tip_rot,
            state.tip_twist,
            np.zeros(7),
            state.wrench,
            ref.pos,
            ref.force_n,
            0.0,
            self._prev_action,
        )
        self._obs_prev = obs.copy()
        return obs, {"t_s": 0.0, "f_ref_n": ref.force_n, "f_meas_n": float(state.wrench[2])}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One agent tick: superpose the human's delayed press, run the control substeps, score."""
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        cmd = self.actions.command(a, self._human_next)
        # the superposed command passes the actuation lag (first order) before it reaches the controller
        applied = self._applied
        if self._step == 0 or self._alpha >= 1.0:
            applied[:] = cmd.executed_action
        else:
            applied += self._alpha * (cmd.executed_action - applied)
        if self._ai_only:  # the observation's z^-1: the AI's own action after the same lag
            ai = self._applied_ai
            if self._step == 0 or self._alpha >= 1.0:
                ai[:] = a
            else:
                ai += self._alpha * (a - ai)
        out = self.actions.command(applied)
        F = self._F_ext
        F[0], F[1], F[2] = out.force_x_n, out.force_y_n, -out.press_n
        loop = self.loop
        loop.set_command(F, out.stiffness)
        stats = LoopStats()
        diverged = False
        try:
            res = loop.substeps(self.substeps, stats)
            tau = res.tau
            f_cmd_z = float(res.F_cmd[2])
        except SimulationDivergedError:
            diverged = True
            tau = np.zeros(7)
            f_cmd_z = float("nan")
        state = loop.plant.state()
        t = loop.t
        ref = loop.trajectory.sample(t)
        f_meas = float(state.wrench[2])
        if not np.isfinite(f_meas):
            diverged, f_meas = True, 0.0
        terms = self.reward_fn.terms(
            ref.force_n,
            f_meas,
            float(ref.pos[2]),
            float(state.tip_pos[2]),
            (f_meas - self._f_prev) / self.tick_s,
            float(state.tip_twist[2]),
        )
        reward = terms.total
        if diverged:
            reward -= self.protocol.learning.reward.divergence_penalty
        self._f_prev = f_meas
        self._step += 1
        info: dict[str, Any] = {
            "t_s": t,
            "step": self._step - 1,
            "action_ai": a,
            "action_exec": cmd.executed_action,
            "action_shift": cmd.human_shift,
            "f_human_n": cmd.human_n,
            "f_ai_n": cmd.press_ai_n,
            "f_press_n": out.press_n,
            "f_cmd_z_n": f_cmd_z,
            "f_meas_n": f_meas,
            "f_ref_n": float(ref.force_n),
            "force_error_n": float(ref.force_n) - f_meas,
            "contact": state.contact,
            "stiffness_x": float(out.stiffness[0]),
            "stiffness_y": float(out.stiffness[1]),
            "stiffness_z": float(out.stiffness[2]),
            "f_ai_x_n": out.force_x_n,
            "f_ai_y_n": out.force_y_n,
            "tool_x_m": float(state.tip_pos[0]),
            "tool_y_m": float(state.tip_pos[1]),
            "tool_z_m": float(state.tip_pos[2]),
            "z_ref_m": float(ref.pos[2]),
            "reward": reward,
            **terms._asdict(),
            "saturated_ticks": stats.saturated_ticks,
            "diverged": diverged,
            "obs": self._obs_prev,
            "q": state.q,
            "qd": state.qd,
        }
        self._prev_action[:] = self._applied_ai if self._ai_only else applied
        if self.human is not None and not diverged:
            self._human_next = max(0.0, float(self.human.after_step(info)))
        obs = self.obs_builder.build(
            state.tip_pos,
            state.tip_rot,
            state.tip_twist,
            tau,
            state.wrench,
            ref.pos,
            ref.force_n,
            min(self._step / self.episode_steps, 1.0),
            self._prev_action,
        )
        self._obs_prev = obs.copy()
        truncated = self._step >= self.episode_steps and not diverged
        return obs, float(reward), diverged, truncated, info

    def render(self) -> np.ndarray | None:
        """An RGB frame of the scene (``render_mode="rgb_array"``), from the study camera."""
        if self.render_mode != "rgb_array":
            return None

        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.loop.plant.model, 480, 640)
        self.loop.plant.update_marker()
        self._renderer.update_scene(self.loop.plant.data, camera="study_view")
        return self._renderer.render()

    def close(self) -> None:
        """Release the renderer."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # -- helpers -----------------------------------------------------------------------------------
    def set_human(self, human: HumanForceSource | None) -> None:
        """Attach or detach the human force source (takes effect at the next reset)."""
        self.human = human
