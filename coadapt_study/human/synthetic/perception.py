"""What the synthetic participant perceives: the rumble it feels and the display it sees.

- **The rumble** goes through a delay line of the reaction delay (drawn per participant from the persona's
  range) and is averaged over an integration window (``perception.integration_s``, ~0.5 s: with the
  untrained policy's exploration the rumble flickers, bursts of ~0.2 s); it is felt above an absolute
  threshold (``rumble_threshold``), and a change is noticed when it exceeds a Weber fraction of the
  reference intensity plus a fraction of the rumble's flicker (its sd in the window: a flickering
  vibration masks small changes).
- **The display** (a :class:`~coadapt_study.human.channel.DisplayPercept`) is seen through the same
  reaction delay: the contact marker; its own input and the running dominance, from which, once its own
  input has been steady for ``learning.gauge_settle_s``, it reads the robot's press ``A = H·C/(1-C)``
  (own input H, dominance C: eq. 14 is ``C = A/(A+H)``).

:class:`Perception` holds the participant's fixed senses (thresholds, delay, window); an
:class:`EpisodePercepts` is made fresh each episode and logs what was sensed in it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from coadapt_study.protocol.synthetic import LearningConfig, PerceptionConfig

#: Episode dominance above which the robot's press cannot be estimated (``C/(1-C)`` blows up).
MAX_JUDGED_DOMINANCE = 0.999


class Perception:
    """A participant's senses (constant over the session).

    Args:
        params: thresholds and integration window.
        learning: reading the gauge (``gauge_settle_s``, ``steady_range_n``).
        delay_ticks: its reaction delay in agent ticks.
        tick_s: agent tick period, s.
    """

    def __init__(self, params: PerceptionConfig, learning: LearningConfig, delay_ticks: int, tick_s: float):
        self.params = params
        #: Reaction delay, agent ticks (the rumble is felt and the display seen this late).
        self.delay_ticks = int(delay_ticks)
        #: Integration window of the felt rumble, agent ticks (>= 1).
        self.integ_ticks = max(1, round(params.integration_s / tick_s))
        #: The robot's press is read off the gauge once its own input was steady this many ticks (>= 1).
        self.gauge_ticks = max(1, round(learning.gauge_settle_s / tick_s))
        #: Its input counts as steady while it varies less than this, N.
        self.steady_range_n = learning.steady_range_n

    @property
    def threshold(self) -> float:
        """Weakest rumble intensity felt at all (0..1)."""
        return self.params.rumble_threshold

    def feels(self, r: float) -> bool:
        """The felt intensity ``r`` (0..1) is perceivable."""
        return r >= self.params.rumble_threshold

    def sense(self, rumble_in: Sequence[float]) -> tuple[float, float]:
        """The felt rumble now and its flicker, from the intensities received so far this episode.

        Returns ``(mean, sd)`` of the window of ``integ_ticks`` ending a reaction delay ago; ``(0, 0)``
        before anything has come through the delay.
        """
        j = len(rumble_in) - 1 - self.delay_ticks
        if j < 0:
            return 0.0, 0.0
        window = rumble_in[max(0, j - self.integ_ticks + 1) : j + 1]
        value = sum(window) / len(window)
        return value, math.sqrt(max(0.0, sum(x * x for x in window) / len(window) - value * value))

    def jnd(self, reference: float, flicker: float) -> float:
        """Smallest noticed change of the felt rumble: Weber fraction, masked by the rumble's flicker."""
        p = self.params
        return p.weber_fraction * max(reference, p.rumble_threshold) + p.flicker_fraction * flicker

    def delayed(self, seen: Sequence[bool]) -> bool:
        """The contact marker as seen now: the display of a reaction delay ago (touching at the start)."""
        j = len(seen) - 1 - self.delay_ticks
        return True if j < 0 else seen[j]


class EpisodePercepts:
    """What the participant sensed in one episode, tick by tick (made fresh each episode)."""

    def __init__(self, perception: Perception) -> None:
        self.perception = perception
        self.rumble_in: list[float] = []  # intensities received (before the delay), 0..1
        self.felt: list[float] = []  # felt rumble per read, 0..1
        self.contact_seen: list[bool] = []  # contact marker per observed display
        self.dominance_seen: list[float] = []  # running dominance per observed display, 0..1
        self.own_seen: list[float] = []  # its own input per observed display, N
        self.robot_seen: list[float] = []  # the robot's press read off the gauge while steady, N
        self.flicker = 0.0  # sd of the delayed rumble over the integration window (the last felt)

    def receive(self, intensity: float) -> None:
        """A rumble intensity (0..1) arrives at the hand."""
        self.rumble_in.append(intensity)

    def feel(self) -> float:
        """The rumble felt at this read (0..1), logged; updates :attr:`flicker`."""
        value, self.flicker = self.perception.sense(self.rumble_in)
        self.felt.append(value)
        return value

    def see(self, contact: bool, own_n: float, dominance: float) -> None:
        """Look at the display: contact marker, own input (N), running dominance (0..1)."""
        self.contact_seen.append(contact)
        self.dominance_seen.append(dominance)
        self.own_seen.append(own_n)
        p = self.perception
        recent = self.own_seen[-p.gauge_ticks :]
        steady = len(recent) >= p.gauge_ticks and max(recent) - min(recent) <= p.steady_range_n
        if steady and own_n > 0.0 and dominance < MAX_JUDGED_DOMINANCE:
            # its input has been steady for the gauge to settle: C = A / (A + H)  =>  A = H C / (1 - C)
            self.robot_seen.append(own_n * dominance / (1.0 - dominance))

    def contact_now(self) -> bool:
        """The contact marker as seen now (through the reaction delay)."""
        return self.perception.delayed(self.contact_seen)

    def felt_ticks(self) -> int:
        """Reads with a perceivable rumble."""
        return sum(1 for r in self.felt if self.perception.feels(r))

    def felt_any(self) -> bool:
        """A rumble was perceivable at some read of the episode."""
        return any(self.perception.feels(r) for r in self.felt)

    def last_means(self, n: int) -> tuple[float, float, float]:
        """Mean felt rumble, own input (N) and dominance over the last ``n`` ticks (0, 0, 1 if none)."""
        felt, own, dom = self.felt[-n:], self.own_seen[-n:], self.dominance_seen[-n:]
        return (
            sum(felt) / len(felt) if felt else 0.0,
            sum(own) / len(own) if own else 0.0,
            sum(dom) / len(dom) if dom else 1.0,
        )

    def late_display(self, late: int) -> tuple[float, float]:
        """Mean displayed dominance (0..1, 1 if none) and own input (N) over the last ``late`` ticks."""
        dom_late = self.dominance_seen[-late:]
        own_late = self.own_seen[-late:]
        dominance = sum(dom_late) / len(dom_late) if dom_late else 1.0
        own = sum(own_late) / len(own_late) if own_late else 0.0
        return dominance, own

    def late_rumble(self, late: int) -> float:
        """Mean felt rumble over the last ``late`` reads (0 if none)."""
        felt_late = self.felt[-late:]
        return sum(felt_late) / len(felt_late) if felt_late else 0.0

    def robot_press(self) -> float | None:
        """The robot's press as read off the gauge in this episode (median of the readings), N."""
        return float(np.median(self.robot_seen)) if self.robot_seen else None
