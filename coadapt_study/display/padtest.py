"""``coadapt devices --test``: a pad check page in a window, for the experimenter before a session.

The page shows, live: the press stick's value as the force the participant would add (the same shaping as
in the tasks: dead zone, inversion, exponent); a rumble sweep along eq. 13's curve, the force error moving
back and forth over ±3 σ_w (a triangle wave of :data:`SWEEP_PERIOD_S`) while the pad vibrates at the
curve's intensity; and a button checklist (✕, ○, △, OPTIONS, the d-pad), each turning green once pressed.

With a virtual pad (``--virtual``) the stick sweeps and the buttons are pressed in turn by themselves.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from coadapt_study.display.pages import style as st
from coadapt_study.display.pages.style import ScaledCanvas
from coadapt_study.human.devices.base import pygame_with_events
from coadapt_study.human.devices.dualshock import DualShockDevice
from coadapt_study.human.feedback import vibrotactile_intensity
from coadapt_study.protocol.human import HumanConfig

#: Period of the rumble sweep (one pass from -3 σ_w to +3 σ_w and back), s.
SWEEP_PERIOD_S = 6.0
#: Frame period of the check page, s.
FRAME_S = 1.0 / 30.0
#: Period of the virtual stick's sweep, s; a virtual button is pressed every VIRTUAL_BUTTON_S.
VIRTUAL_SWEEP_PERIOD_S = 2.0
VIRTUAL_BUTTON_S = 0.25
#: The checklist: control name (``DualShockDevice.held_buttons``) and its label.
CHECKS = (
    ("confirm", "✕  cross: confirm / start"),
    ("back", "○  circle: back"),
    ("end_early", "△  triangle: end early"),
    ("pause", "OPTIONS: pause"),
    ("up", "d-pad ▲"),
    ("down", "d-pad ▼"),
    ("left", "d-pad ◀"),
    ("right", "d-pad ▶"),
)
#: Raw buttons of SDL's virtual DualShock 4 for the checklist (SDL game-controller order).
_VIRTUAL_BUTTONS = (0, 1, 3, 6, 11, 12, 13, 14)
OK: st.Color = (46, 150, 80)


def sweep_error(t_s: float, amplitude_n: float, period_s: float = SWEEP_PERIOD_S) -> float:
    """Force error of the sweep at ``t_s``: a triangle wave from ``-amplitude_n`` to ``+amplitude_n``, N."""
    phase = (t_s / period_s) % 1.0
    return amplitude_n * (4.0 * phase - 1.0 if phase < 0.5 else 3.0 - 4.0 * phase)


@dataclass
class PadCheck:
    """What the page shows at one frame, and what was seen so far."""

    pad_name: str
    force_max_n: float
    seconds: float
    t_s: float = 0.0
    stick: float = 0.0
    force_n: float = 0.0
    error_n: float = 0.0
    rumble: float = 0.0
    connected: bool = True
    held: dict[str, bool] = field(default_factory=dict)
    seen: set[str] = field(default_factory=set)
    max_force_n: float = 0.0
    rumble_sent: int = 0


class PadTestView(ScaledCanvas):
    """Draws a :class:`PadCheck` page (1280×720 layout, scaled with the height)."""

    def __init__(
        self, pygame: Any, size: tuple[int, int], curve: Callable[[float], float], amp_n: float
    ) -> None:
        super().__init__(pygame, size)
        self.curve = curve
        self.amp = amp_n

    def draw(self, surface: Any, s: PadCheck) -> None:
        pg = self._pg
        w, h = self.size
        m = round(0.0625 * w)
        surface.fill(st.PAGE)
        self.text(surface, "Pad check", 30, st.INK, (m, self.px(20)), bold=True)
        state = s.pad_name if s.connected else f"{s.pad_name}: UNPLUGGED"
        self.text(surface, state, 20, st.INK if s.connected else st.WARN, (m + self.px(190), self.px(30)))
        self.text(
            surface, f"{s.t_s:4.1f} s of {s.seconds:g} s", 20, st.MUTED, (w - m, self.px(30)), "topright"
        )
        pg.draw.line(surface, st.RULE, (m, self.px(76)), (w - m, self.px(76)), 2)
        top = self.px(100)
        self._stick(surface, s, (m, top, self.px(260), self.px(500)))
        self._rumble(surface, s, (m + self.px(330), top, self.px(460), self.px(500)))
        self._buttons(surface, s, (m + self.px(860), top, w - 2 * m - self.px(860), self.px(500)))
        fy = h - self.px(92)
        pg.draw.line(surface, st.RULE, (m, fy), (w - m, fy), 2)
        hint = (
            "Push the right stick forward: the bar follows.   Feel the rumble rise and fall with the curve."
            "   Press every button once.   Esc: stop"
        )
        self.text(surface, hint, 18, st.MUTED, (m, fy + self.px(34)), "midleft")

    def _stick(self, surface: Any, s: PadCheck, rect: tuple[int, int, int, int]) -> None:
        pg = self._pg
        x, y, _, h = rect
        self.text(surface, "Stick → press force", 22, st.INK, (x, y), bold=True)
        bx, by, bw, bh = x, y + self.px(50), self.px(70), h - self.px(130)
        pg.draw.rect(surface, st.SCROLL_TRACK, (bx, by, bw, bh))
        fill = round(min(1.0, s.force_n / s.force_max_n) * bh)
        if fill:
            pg.draw.rect(surface, st.ACCENT, (bx, by + bh - fill, bw, fill))
        for i in range(6):
            value = s.force_max_n * i / 5
            ty = by + bh - round(bh * i / 5)
            pg.draw.line(surface, st.MUTED, (bx + bw, ty), (bx + bw + self.px(6), ty), 2)
            self.text(surface, f"{value:.0f}", 16, st.MUTED, (bx + bw + self.px(10), ty), "midleft")
        self.text(
            surface, f"{s.force_n:.0f} N", 44, st.ACCENT, (bx + bw + self.px(60), by + self.px(10)), bold=True
        )
        self.text(surface, f"stick {s.stick:+.2f}", 20, st.INK, (bx + bw + self.px(60), by + self.px(70)))
        self.text(
            surface, f"max {s.max_force_n:.0f} N", 20, st.MUTED, (bx + bw + self.px(60), by + self.px(100))
        )

    def _rumble(self, surface: Any, s: PadCheck, rect: tuple[int, int, int, int]) -> None:
        pg = self._pg
        x, y, w, h = rect
        self.text(surface, "Rumble sweep (eq. 13)", 22, st.INK, (x, y), bold=True)
        px0, py0 = x + self.px(50), y + self.px(60)
        pw, ph = w - self.px(70), h - self.px(190)
        pg.draw.rect(surface, st.BOX, (px0, py0, pw, ph))
        pg.draw.rect(surface, st.RULE, (px0, py0, pw, ph), 2)

        def to_px(err: float, level: float) -> tuple[int, int]:
            return (px0 + round((err + self.amp) / (2 * self.amp) * pw), py0 + ph - round(level * ph))

        points = [
            to_px(-self.amp + 2 * self.amp * i / 120, self.curve(-self.amp + 2 * self.amp * i / 120))
            for i in range(121)
        ]
        pg.draw.lines(surface, st.MUTED, False, points, max(1, self.px(3)))
        for level in (0.0, 0.5, 1.0):
            self.text(
                surface, f"{level:.1f}", 16, st.MUTED, (px0 - self.px(8), to_px(0, level)[1]), "midright"
            )
        for err in (-self.amp, 0.0, self.amp):
            self.text(
                surface,
                f"{err:+.0f}" if err else "0",
                16,
                st.MUTED,
                (to_px(err, 0)[0], py0 + ph + self.px(6)),
                "midtop",
            )
        self.text(surface, "force error (N)", 16, st.MUTED, (px0 + pw // 2, py0 + ph + self.px(28)), "midtop")
        cx, cy = to_px(s.error_n, s.rumble)
        pg.draw.circle(surface, st.WARN, (cx, cy), self.px(9))
        self.text(
            surface,
            f"error {s.error_n:+5.1f} N  →  vibration {s.rumble:.2f}",
            22,
            st.INK,
            (px0, py0 + ph + self.px(66)),
            bold=True,
        )

    def _buttons(self, surface: Any, s: PadCheck, rect: tuple[int, int, int, int]) -> None:
        pg = self._pg
        x, y, _, _ = rect
        self.text(surface, f"Buttons ({len(s.seen)} of {len(CHECKS)} checked)", 22, st.INK, (x, y), bold=True)
        ry = y + self.px(50)
        for name, label in CHECKS:
            held, seen = s.held.get(name, False), name in s.seen
            box = (x, ry, self.px(30), self.px(30))
            color = st.ACCENT if held else (OK if seen else st.SCROLL_TRACK)
            pg.draw.rect(surface, color, box, border_radius=self.px(6))
            if seen and not held:
                a, b, c = (
                    (x + self.px(7), ry + self.px(16)),
                    (x + self.px(13), ry + self.px(22)),
                    (x + self.px(24), ry + self.px(8)),
                )
                pg.draw.lines(surface, st.ACCENT_TEXT, False, [a, b, c], max(1, self.px(3)))
            self.text(
                surface,
                label,
                20,
                st.INK if seen else st.MUTED,
                (x + self.px(44), ry + self.px(15)),
                "midleft",
            )
            ry += self.px(48)


@dataclass(frozen=True)
class PadTestResult:
    """What a pad check saw."""

    pad_name: str
    seconds: float
    max_force_n: float
    buttons_seen: tuple[str, ...]
    rumble_commands: int


def run_pad_test(
    cfg: HumanConfig,
    seconds: float,
    *,
    window: bool = True,
    virtual_pad: Any = None,
    screenshot: str | Path | None = None,
    report: Callable[[PadCheck], None] | None = None,
    report_every_s: float = 0.1,
) -> PadTestResult:
    """Open the pad, show the check page for ``seconds`` (or until Esc / the window closes).

    Args:
        cfg: the protocol's ``human`` section (pad selection and shaping, eq. 13 parameters).
        seconds: how long to run, s.
        window: show a window (False: draw off-screen only, e.g. for a screenshot).
        virtual_pad: a :class:`~coadapt_study.human.devices.virtual.VirtualPad` that is moved by itself.
        screenshot: save the last frame as PNG here.
        report: called every ``report_every_s`` with the current state (the terminal's lines).
    """

    pg = pygame_with_events()
    size = (cfg.display.width, cfg.display.height)
    fb = cfg.feedback
    amp = 3.0 * fb.sigma_w
    screen = pg.display.set_mode(size) if window else None
    if screen is not None:
        pg.display.set_caption("coadapt: pad check")
    frame = pg.Surface(size)
    view = PadTestView(pg, size, lambda e: vibrotactile_intensity(e, fb), amp)
    with DualShockDevice(cfg.device.dualshock, cfg.device.force_max_n) as device:
        check = PadCheck(device.name, cfg.device.force_max_n, seconds)
        start = time.monotonic()
        next_report = 0.0
        while (t := time.monotonic() - start) < seconds:
            if virtual_pad is not None:
                _drive_virtual(virtual_pad, device, t)
            quit_now = any(
                e.type == pg.QUIT or (e.type == pg.KEYDOWN and e.key == pg.K_ESCAPE)
                for e in pg.event.get(exclude=device.event_types)
            )
            cmd = device.read()
            check.t_s, check.connected = t, cmd.connected
            check.stick = device.stick_value()
            check.force_n = cmd.force_n
            check.max_force_n = max(check.max_force_n, cmd.force_n)
            check.error_n = sweep_error(t, amp)
            check.rumble = vibrotactile_intensity(check.error_n, fb)
            device.send_feedback(check.rumble)
            check.rumble_sent += 1
            check.held = device.held_buttons()
            check.seen |= {k for k, v in check.held.items() if v}
            view.draw(frame, check)
            if screen is not None:
                screen.blit(frame, (0, 0))
                pg.display.flip()
            if report is not None and t >= next_report:
                report(check)
                next_report += report_every_s
            if quit_now:
                break
            time.sleep(FRAME_S)
        device.send_feedback(0.0)
    if screenshot is not None:
        path = Path(screenshot)
        path.parent.mkdir(parents=True, exist_ok=True)
        pg.image.save(frame, str(path))
    seen = tuple(name for name, _ in CHECKS if name in check.seen)
    return PadTestResult(check.pad_name, check.t_s, check.max_force_n, seen, check.rumble_sent)


def _drive_virtual(pad: Any, device: Any, t: float) -> None:
    """The virtual pad's stick sweeps; its buttons are pressed one after the other."""
    if device.layout is not None:
        pad.set_axis(device.layout.axis, -0.5 - 0.5 * math.sin(2 * math.pi * t / VIRTUAL_SWEEP_PERIOD_S))
    k = int(t / VIRTUAL_BUTTON_S)
    for i, raw in enumerate(_VIRTUAL_BUTTONS):
        pad.set_button(raw, i == k % len(_VIRTUAL_BUTTONS) and k < 2 * len(_VIRTUAL_BUTTONS))
