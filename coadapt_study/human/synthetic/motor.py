"""The hand on the stick: how the synthetic participant's intended press becomes a press force.

The intended press moves towards the target at most ``motor.slew_limit_n_per_s``; white noise
(``noise_sd_n`` per agent tick) and a slow Ornstein-Uhlenbeck drift (stationary sd ``drift_sd_n``, time
constant ``drift_tau_s``) are added; the result is clipped to ``0 .. force_max_n``. The drift carries over
from one episode to the next (it is the hand's, not the episode's); the stick starts each episode released.
"""

from __future__ import annotations

import math

import numpy as np

from coadapt_study.protocol.synthetic import MotorConfig


class Motor:
    """Slew-limited intention plus drift and noise (see the module docstring).

    Args:
        params: noise, drift and speed limit.
        tick_s: agent tick period, s.
        force_max_n: full-scale press force, N.
        rng: the motor noise stream (its first draw is the drift's starting value).
    """

    def __init__(self, params: MotorConfig, tick_s: float, force_max_n: float, rng: np.random.Generator):
        self.params = params
        self.force_max_n = float(force_max_n)
        self.rng = rng
        #: Fastest change of the intended press per agent tick, N.
        self.slew_n = params.slew_limit_n_per_s * tick_s
        self._drift_a = math.exp(-tick_s / params.drift_tau_s)  # OU decay per tick
        self._drift_b = params.drift_sd_n * math.sqrt(1.0 - self._drift_a**2)  # keeps the drift's sd
        self.drift_n = float(rng.normal(0.0, params.drift_sd_n))  # the drift now, N
        #: The intended press (the stick without noise), N.
        self.u = 0.0

    def release(self) -> None:
        """Let the stick go (an episode starts from rest)."""
        self.u = 0.0

    def press(self, target_n: float) -> float:
        """The press force of this tick towards ``target_n``: slew-limited + drift + noise, clipped, N."""
        du = target_n - self.u
        if du != 0.0:
            self.u = target_n if abs(du) <= self.slew_n else self.u + math.copysign(self.slew_n, du)
        z_drift, z_noise = self.rng.standard_normal(2)
        self.drift_n = self._drift_a * self.drift_n + self._drift_b * float(z_drift)
        force = self.u + self.drift_n + self.params.noise_sd_n * float(z_noise)
        return min(max(force, 0.0), self.force_max_n)
