"""What the participant's display shows at one agent tick: the percept a person (or the synthetic
participant) may act on. It lives below the devices and the channel, which both hand it on."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class DisplayPercept:
    """What the participant's display shows at one agent tick: all a participant can see.

    Deliberately without the force error, the measured force and the reference force.

    Attributes:
        contact: the red contact marker is visible (the tool touches the surface).
        human_force_n: the participant's own current input, N (the last press read from the device).
        dominance: running dominance score C (eq. 14) in [0, 1]; 0 = human, 1 = robot.
        t_s: episode time, s.
        step: agent tick index in the episode (0-based).
    """

    contact: bool
    human_force_n: float
    dominance: float
    t_s: float
    step: int
