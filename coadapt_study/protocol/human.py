"""The human side of the protocol: feedback (paper eqs. 13, 14) and input devices.

``HumanConfig()`` is the paper's setting (section II.D). It is mounted in the top-level protocol as the
``human:`` section (see ``protocols/coadaptation.yaml`` for the YAML text with units).

Force sign convention: the human's force is a *press* magnitude in N, ``0 .. force_max_n``, acting along
-z. The force error ``e`` fed to eq. 13 is in N.

Pad indices follow SDL's game-controller order (the ``SDL_GameControllerAxis`` / ``SDL_GameControllerButton``
enums), which is also the raw joystick order of SDL's HIDAPI PS4 driver and of the virtual pad in
:mod:`coadapt_study.human.devices.virtual`:

- axes: 0 left x, 1 left y, 2 right x, **3 right y**, 4 L2, 5 R2 (sticks: up/left is negative);
- buttons: **0 ✕ (a)**, 1 ○ (b), 2 □ (x), **3 △ (y)**, 4 SHARE (back), 5 PS (guide), **6 OPTIONS (start)**,
  7 L3, 8 R3, 9 L1, 10 R1, 11-14 d-pad up/down/left/right, 15 touchpad/misc.

Other drivers number differently (Linux evdev ``hid-playstation``: right y is axis 4, △ is button 2), so with
``resolve_from_mapping`` the device translates these indices through SDL's game-controller mapping of the
pad it opened; the indices are used as raw joystick indices only when SDL has no mapping for the pad.
"""

from __future__ import annotations

import re
from typing import Annotated

from pydantic import Field, field_validator, model_validator

from coadapt_study.protocol.base import StrictModel

#: Sony's USB vendor id (DualShock 4: product 0x05c4 / 0x09cc, wireless adaptor 0x0ba0).
SONY_VENDOR_ID = 0x054C


class FeedbackConfig(StrictModel):
    """Eq. 13 (vibrotactile) and the display's running eq. 14 (dominance).

    ``Feedback(e) = a·N(e|mu, sigma_w²) + b·N(e|mu, sigma_n²)`` with unnormalised Gaussians, divided by
    its peak ``a + b`` so the rumble intensity is in [0, 1] and 1 at ``e = mu``.
    """

    a: float = Field(0.75, ge=0.0, le=10.0, description="weight of the wide Gaussian (dimensionless)")
    b: float = Field(1.0, ge=0.0, le=10.0, description="weight of the narrow Gaussian (dimensionless)")
    sigma_w: float = Field(12.0, gt=0.0, le=500.0, description="width of the wide Gaussian, N of force error")
    sigma_n: float = Field(
        6.0, gt=0.0, le=500.0, description="width of the narrow Gaussian, N of force error"
    )
    mu: float = Field(0.0, ge=-500.0, le=500.0, description="force error of peak feedback, N")
    dominance_window_s: float = Field(
        1.0, gt=0.0, le=60.0, description="window of the display's running dominance, s"
    )

    @model_validator(mode="after")
    def _weights_not_both_zero(self) -> FeedbackConfig:
        if self.a + self.b <= 0.0:
            raise ValueError(f"a + b must be > 0 (got a={self.a}, b={self.b})")
        return self


class DualShockButtons(StrictModel):
    """Buttons that produce events, as SDL game-controller button indices (see the module docstring)."""

    confirm: int = Field(0, ge=0, le=31, description="✕ (cross, SDL 'a'): confirm / start the episode")
    end_early: int = Field(3, ge=0, le=31, description="△ (triangle, SDL 'y'): end the episode early")
    pause: int = Field(6, ge=0, le=31, description="OPTIONS (SDL 'start'): pause / resume")
    back: int = Field(1, ge=0, le=31, description="○ (circle, SDL 'b'): go back on a questionnaire page")

    @model_validator(mode="after")
    def _distinct(self) -> DualShockButtons:
        chosen = [self.confirm, self.end_early, self.pause, self.back]
        if len(set(chosen)) != len(chosen):
            raise ValueError(f"buttons must be distinct (got confirm, end_early, pause, back = {chosen})")
        return self


class DualShockConfig(StrictModel):
    """A PS4 DualShock read through pygame/SDL: which pad, the press axis and its shaping, rumble, buttons."""

    vendor_id: int = Field(SONY_VENDOR_ID, ge=0, le=0xFFFF, description="USB vendor id that selects the pad")
    name_pattern: str = Field(
        "PS4|DualShock|Wireless Controller|Sony",
        description="regular expression on the SDL name; a pad matches by vendor id or by this name",
    )
    index: int | None = Field(
        None, ge=0, le=63, description="SDL device index to use; overrides the matching"
    )
    resolve_from_mapping: bool = Field(
        True, description="translate axis/buttons through SDL's game-controller mapping of the pad"
    )
    axis: int = Field(
        3, ge=0, le=15, description="press axis: SDL game-controller axis 3 = right stick vertical"
    )
    dead_zone: float = Field(0.08, ge=0.0, le=0.5, description="stick deflection read as zero (fraction)")
    invert: bool = Field(
        True, description="true: pushing the stick forward (SDL negative) presses harder; pulling gives 0"
    )
    response_exponent: float = Field(
        1.0, gt=0.0, le=5.0, description="force = force_max·u**exponent; 1 linear, >1 finer near zero"
    )
    rumble_low_weight: float = Field(
        1.0, ge=0.0, le=1.0, description="low-frequency motor = weight·intensity"
    )
    rumble_high_weight: float = Field(
        1.0, ge=0.0, le=1.0, description="high-frequency motor = weight·intensity"
    )
    rumble_duration_ms: int = Field(
        100, gt=0, le=65535, description="each rumble command lasts this long; refreshed every agent tick, ms"
    )
    buttons: DualShockButtons = DualShockButtons()
    unplug_ramp_s: float = Field(
        0.5, ge=0.0, le=10.0, description="force ramps to zero over this time when unplugged, s"
    )

    @field_validator("name_pattern")
    @classmethod
    def _pattern_compiles(cls, value: str) -> str:
        try:
            re.compile(value)
        except re.error as exc:
            raise ValueError(f"not a regular expression ({exc})") from exc
        return value


class KeyboardKeys(StrictModel):
    """pygame key names (``pygame.key.key_code``) of the keyboard fallback."""

    up: str = Field("up", description="hold to press harder")
    down: str = Field("down", description="hold to press less")
    confirm: str = Field("return", description="confirm / start the episode")
    end_early: str = Field("e", description="end the episode early")
    pause: str = Field("p", description="pause / resume")

    @model_validator(mode="after")
    def _distinct(self) -> KeyboardKeys:
        chosen = [self.up, self.down, self.confirm, self.end_early, self.pause]
        if len({k.lower() for k in chosen}) != len(chosen):
            raise ValueError(f"keys must be distinct (got {chosen})")
        return self


class KeyboardConfig(StrictModel):
    """Keyboard fallback: holding a key ramps the press force at a fixed rate."""

    ramp_rate_n_per_s: float = Field(
        100.0, gt=0.0, le=10_000.0, description="force change while up/down is held, N/s"
    )
    keys: KeyboardKeys = KeyboardKeys()


class DeviceConfig(StrictModel):
    """Input devices of the human agent."""

    force_max_n: float = Field(
        100.0, gt=0.0, le=300.0, description="full-scale press force (stick fully forward), N"
    )
    dualshock: DualShockConfig = DualShockConfig()
    keyboard: KeyboardConfig = KeyboardConfig()


class DisplayConfig(StrictModel):
    """The participant's window: size in pixels, the scene's render scale (the MuJoCo image is rendered at
    this fraction of its panel and scaled up: 0.5 renders ~4x fewer pixels), and how often to draw
    (every ``draw_every`` agent ticks)."""

    width: Annotated[int, Field(ge=320, le=3840)] = 1280
    height: Annotated[int, Field(ge=240, le=2160)] = 720
    render_scale: Annotated[float, Field(ge=0.1, le=1.0)] = 0.5
    draw_every: Annotated[int, Field(ge=1, le=50)] = 1


class HumanConfig(StrictModel):
    """The ``human:`` protocol section; ``HumanConfig()`` is the paper's setting."""

    feedback: FeedbackConfig = FeedbackConfig()
    device: DeviceConfig = DeviceConfig()
    display: DisplayConfig = DisplayConfig()
