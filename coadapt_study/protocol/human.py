"""The human side of the protocol: feedback (paper eqs. 13, 14) and input devices.

The paper's setting (section II.D) is the ``human:`` section of ``protocols/coadaptation.yaml`` (the YAML
text with units). What a participant feels, sees and does is required there; the only defaults are the
fields that change neither: which pad is opened (``vendor_id``, ``name_pattern``, ``index``), how long
each rumble command lasts (``rumble_duration_ms``: it is refreshed every agent tick, so the felt
intensity is the same) and the display's rendering cost (``render_scale``, ``draw_every``).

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

from pydantic import Field, field_validator, model_validator

from coadapt_study.protocol.base import Bool, Float, Int, StrictModel

#: Sony's USB vendor id (DualShock 4: product 0x05c4 / 0x09cc, wireless adaptor 0x0ba0).
SONY_VENDOR_ID = 0x054C


class FeedbackConfig(StrictModel):
    """Eq. 13 (vibrotactile) and the display's running eq. 14 (dominance).

    ``Feedback(e) = a·N(e|mu, sigma_w²) + b·N(e|mu, sigma_n²)`` with unnormalised Gaussians, divided by
    its peak ``a + b`` so the rumble intensity is in [0, 1] and 1 at ``e = mu``.
    """

    a: Float = Field(ge=0.0, le=10.0, description="weight of the wide Gaussian (dimensionless)")
    b: Float = Field(ge=0.0, le=10.0, description="weight of the narrow Gaussian (dimensionless)")
    sigma_w: Float = Field(gt=0.0, le=500.0, description="width of the wide Gaussian, N of force error")
    sigma_n: Float = Field(gt=0.0, le=500.0, description="width of the narrow Gaussian, N of force error")
    mu: Float = Field(ge=-500.0, le=500.0, description="force error of peak feedback, N")
    dominance_window_s: Float = Field(
        gt=0.0, le=60.0, description="window of the display's running dominance, s"
    )

    @model_validator(mode="after")
    def _weights_not_both_zero(self) -> FeedbackConfig:
        if self.a + self.b <= 0.0:
            raise ValueError(f"a + b must be > 0 (got a={self.a}, b={self.b})")
        return self


class DualShockButtons(StrictModel):
    """Buttons that produce events, as SDL game-controller button indices (see the module docstring)."""

    confirm: Int = Field(ge=0, le=31, description="✕ (cross, SDL 'a'): confirm / start the episode")
    end_early: Int = Field(ge=0, le=31, description="△ (triangle, SDL 'y'): end the episode early")
    pause: Int = Field(ge=0, le=31, description="OPTIONS (SDL 'start'): pause / resume")
    back: Int = Field(ge=0, le=31, description="○ (circle, SDL 'b'): go back on a questionnaire page")

    @model_validator(mode="after")
    def _distinct(self) -> DualShockButtons:
        chosen = [self.confirm, self.end_early, self.pause, self.back]
        if len(set(chosen)) != len(chosen):
            raise ValueError(f"buttons must be distinct (got confirm, end_early, pause, back = {chosen})")
        return self


class DualShockConfig(StrictModel):
    """A PS4 DualShock read through pygame/SDL: which pad, the press axis and its shaping, rumble, buttons."""

    vendor_id: Int = Field(SONY_VENDOR_ID, ge=0, le=0xFFFF, description="USB vendor id that selects the pad")
    name_pattern: str = Field(
        "PS4|DualShock|Wireless Controller|Sony",
        max_length=200,
        description="regular expression on the SDL name; a pad matches by vendor id or by this name",
    )
    index: Int | None = Field(
        None, ge=0, le=63, description="SDL device index to use; overrides the matching"
    )
    resolve_from_mapping: Bool = Field(
        description="translate axis/buttons through SDL's game-controller mapping of the pad"
    )
    axis: Int = Field(
        ge=0, le=15, description="press axis: SDL game-controller axis 3 = right stick vertical"
    )
    dead_zone: Float = Field(ge=0.0, le=0.5, description="stick deflection read as zero (fraction)")
    invert: Bool = Field(
        description="true: pushing the stick forward (SDL negative) presses harder; pulling gives 0"
    )
    response_exponent: Float = Field(
        gt=0.0, le=5.0, description="force = force_max·u**exponent; 1 linear, >1 finer near zero"
    )
    rumble_low_weight: Float = Field(ge=0.0, le=1.0, description="low-frequency motor = weight·intensity")
    rumble_high_weight: Float = Field(ge=0.0, le=1.0, description="high-frequency motor = weight·intensity")
    rumble_duration_ms: Int = Field(
        100, gt=0, le=65535, description="each rumble command lasts this long; refreshed every agent tick, ms"
    )
    buttons: DualShockButtons = Field(description="which pad buttons confirm, end early, pause, go back")
    unplug_ramp_s: Float = Field(
        ge=0.0, le=10.0, description="force ramps to zero over this time when unplugged, s"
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

    up: str = Field(description="hold to press harder")
    down: str = Field(description="hold to press less")
    confirm: str = Field(description="confirm / start the episode")
    end_early: str = Field(description="end the episode early")
    pause: str = Field(description="pause / resume")

    @model_validator(mode="after")
    def _distinct(self) -> KeyboardKeys:
        chosen = [self.up, self.down, self.confirm, self.end_early, self.pause]
        if len({k.lower() for k in chosen}) != len(chosen):
            raise ValueError(f"keys must be distinct (got {chosen})")
        return self


class KeyboardConfig(StrictModel):
    """Keyboard fallback: holding a key ramps the press force at a fixed rate."""

    ramp_rate_n_per_s: Float = Field(
        gt=0.0, le=10_000.0, description="force change while up/down is held, N/s"
    )
    keys: KeyboardKeys = Field(description="pygame key names of the keyboard fallback")


class DeviceConfig(StrictModel):
    """Input devices of the human agent."""

    force_max_n: Float = Field(
        gt=0.0, le=300.0, description="full-scale press force (stick fully forward), N"
    )
    dualshock: DualShockConfig = Field(description="the PS4 pad: which one, its press axis, rumble, buttons")
    keyboard: KeyboardConfig = Field(description="the keyboard fallback")


class DisplayConfig(StrictModel):
    """The participant's window: size in pixels, the scene's render scale (the MuJoCo image is rendered at
    this fraction of its panel and scaled up: 0.5 renders ~4x fewer pixels), and how often to draw
    (every ``draw_every`` agent ticks)."""

    width: Int = Field(ge=320, le=3840, description="window width, px")
    height: Int = Field(ge=240, le=2160, description="window height, px")
    render_scale: Float = Field(
        0.5, ge=0.1, le=1.0, description="the scene is rendered at this fraction of its panel and scaled up"
    )
    draw_every: Int = Field(1, ge=1, le=50, description="draw every n-th agent tick (50 Hz / n frames per s)")


class HumanConfig(StrictModel):
    """The ``human:`` protocol section: feedback, input devices, the participant's window."""

    feedback: FeedbackConfig = Field(description="eq. 13 (rumble) and the display's eq. 14 (dominance)")
    device: DeviceConfig = Field(description="the human's input devices")
    display: DisplayConfig = Field(description="the participant's window")
