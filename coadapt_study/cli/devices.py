"""``coadapt devices``: list the pads SDL sees, optionally test one live (stick, force, rumble).

``--virtual`` first attaches the virtual PS4 pad (:mod:`coadapt_study.human.devices.virtual`) so the command
works on a machine without a pad; in ``--test`` mode its stick then sweeps by itself. The pad selection and
shaping are the paper's defaults (``HumanConfig().device``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from contextlib import contextmanager

import typer

from coadapt_study.errors import CoadaptError, DeviceError
from coadapt_study.protocol.human import DeviceConfig, HumanConfig

#: Live-test print period, s; rumble alternates on/off every RUMBLE_PULSE_S.
TEST_PRINT_PERIOD_S = 0.1
RUMBLE_PULSE_S = 0.5
#: Period of the virtual stick's sweep in ``--virtual --test``, s.
VIRTUAL_SWEEP_PERIOD_S = 2.0


@contextmanager
def _maybe_virtual(enabled: bool) -> Iterator[object | None]:
    if not enabled:
        yield None
        return
    from coadapt_study.human.devices.virtual import VirtualPad

    with VirtualPad() as pad:
        yield pad


def _fmt_id(value: int | None) -> str:
    return "----" if value is None else f"{value:04x}"


def list_command(cfg: DeviceConfig, require: bool) -> int:
    """Print one line per pad; returns the number of matching pads. ``require`` raises if none matches."""
    from coadapt_study.human.devices import list_pads

    pads = list_pads(cfg.dualshock)
    if not pads:
        typer.echo("no joysticks found")
    for p in pads:
        typer.echo(
            f"#{p.index}  {p.name!r}  guid={p.guid}  vid:pid={_fmt_id(p.vendor_id)}:{_fmt_id(p.product_id)}  "
            f"axes={p.axes} buttons={p.buttons} hats={p.hats}  {'PS4 match' if p.matches else 'no match'}"
        )
    matching = sum(p.matches for p in pads)
    if require and matching == 0:
        raise DeviceError(f"no PS4 pad found among {len(pads)} joystick(s); connect one (USB or Bluetooth)")
    return matching


def live_test(cfg: DeviceConfig, seconds: float, virtual_pad: object | None) -> None:
    """Show stick value and force for ``seconds`` and pulse the rumble on/off."""
    from coadapt_study.human.devices import DualShockDevice

    with DualShockDevice(cfg.dualshock, cfg.force_max_n) as device:
        typer.echo(f"testing {device.name} for {seconds:g} s (stick forward = press; rumble pulses)")
        start = time.monotonic()
        while (t := time.monotonic() - start) < seconds:
            if virtual_pad is not None and device.layout is not None:
                virtual_pad.set_axis(
                    device.layout.axis, -0.5 - 0.5 * math.sin(2 * math.pi * t / VIRTUAL_SWEEP_PERIOD_S)
                )  # type: ignore[attr-defined]
            cmd = device.read()
            rumble = 1.0 if int(t / RUMBLE_PULSE_S) % 2 == 0 else 0.0
            device.send_feedback(rumble)
            stick = device.stick_value() if cmd.connected else float("nan")
            flags = " ".join(n for n in ("confirm", "end_early", "pause") if getattr(cmd, n))
            state = "" if cmd.connected else "  (unplugged)"
            typer.echo(
                f"t={t:5.2f} s  stick={stick:+.3f}  force={cmd.force_n:6.2f} N  "
                f"rumble={rumble:.0f}  {flags}{state}"
            )
            time.sleep(TEST_PRINT_PERIOD_S)


def register(app: typer.Typer) -> None:
    """Add the ``devices`` command to ``app``."""

    @app.command("devices")
    def devices(
        require: bool = typer.Option(False, "--require", help="Exit non-zero if no PS4 pad is found."),
        test: bool = typer.Option(False, "--test", help="Show live stick value and force, pulse the rumble."),
        seconds: float = typer.Option(5.0, "--seconds", min=0.0, help="Duration of --test, s."),
        virtual: bool = typer.Option(
            False, "--virtual", help="Attach a virtual PS4 pad first (headless demo)."
        ),
    ) -> None:
        """List the game pads SDL sees and whether each matches the PS4 selection; optionally test one."""
        cfg = HumanConfig().device
        try:
            with _maybe_virtual(virtual) as pad:
                list_command(cfg, require or test)
                if test:
                    live_test(cfg, seconds, pad)
        except CoadaptError as exc:
            typer.echo(f"error: {exc}", err=True)
            raise typer.Exit(code=2) from None
