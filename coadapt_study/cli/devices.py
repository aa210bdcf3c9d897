"""``coadapt devices``: list the pads SDL sees, optionally test one live (stick, force, rumble).

``--kinds`` prints the ``--device`` specs instead (:mod:`coadapt_study.human.device_registry`).

``--virtual`` first attaches the virtual PS4 pad (:mod:`coadapt_study.human.devices.virtual`) so the command
works on a machine without a pad; in ``--test`` mode its stick then sweeps and its buttons are pressed by
themselves. ``--test`` shows the pad check page (:mod:`coadapt_study.display.padtest`): the stick as a force,
a rumble sweep along eq. 13, the button checklist. The pad selection and
shaping are the shipped protocol's (``protocols/coadaptation.yaml``, ``human.device``).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated

import typer

from coadapt_study.errors import CoadaptError, DeviceError
from coadapt_study.human.device_registry import device_table_text
from coadapt_study.human.devices import list_pads
from coadapt_study.human.devices.virtual import VirtualPad
from coadapt_study.protocol.human import DeviceConfig, HumanConfig
from coadapt_study.protocol.loader import shipped_protocol

#: Longest ``--test``, s (an hour; ``inf`` would never end).
MAX_TEST_SECONDS = 3600.0


@contextmanager
def _maybe_virtual(enabled: bool) -> Iterator[object | None]:
    if not enabled:
        yield None
        return

    with VirtualPad() as pad:
        yield pad


def _fmt_id(value: int | None) -> str:
    return "----" if value is None else f"{value:04x}"


def list_command(cfg: DeviceConfig, require: bool) -> int:
    """Print one line per pad; returns the number of matching pads. ``require`` raises if none matches."""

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


def live_test(
    cfg: HumanConfig,
    seconds: float,
    virtual_pad: object | None,
    *,
    window: bool = True,
    screenshot: Path | None = None,
) -> None:
    """The pad check page (:mod:`coadapt_study.display.padtest`) for ``seconds``, with a line every 0.1 s."""
    # imports mujoco and pygame: --help stays fast
    from coadapt_study.display.padtest import run_pad_test

    def line(check) -> None:
        state = "" if check.connected else "  (unplugged)"
        held = " ".join(k for k, v in check.held.items() if v)
        typer.echo(
            f"t={check.t_s:5.2f} s  stick={check.stick:+.3f}  force={check.force_n:6.2f} N  "
            f"error={check.error_n:+7.2f} N  rumble={check.rumble:.3f}  {held}{state}"
        )

    typer.echo(f"testing the PS4 pad for {seconds:g} s (stick forward = press; rumble sweeps eq. 13)")
    result = run_pad_test(
        cfg, seconds, window=window, virtual_pad=virtual_pad, screenshot=screenshot, report=line
    )
    typer.echo(
        f"tested {result.pad_name}: max force {result.max_force_n:.0f} N, "
        f"{result.rumble_commands} rumble commands, buttons seen: {', '.join(result.buttons_seen) or 'none'}"
    )
    if screenshot is not None:
        typer.echo(f"screenshot: {screenshot}")


def register(app: typer.Typer) -> None:
    """Add the ``devices`` command to ``app``."""

    @app.command("devices", epilog="Example: coadapt devices --test")
    def devices(
        require: bool = typer.Option(False, "--require", help="Exit non-zero if no PS4 pad is found."),
        test: bool = typer.Option(False, "--test", help="Show live stick value and force, pulse the rumble."),
        seconds: float = typer.Option(
            5.0, "--seconds", min=0.0, max=MAX_TEST_SECONDS, help="Duration of --test, s."
        ),
        virtual: bool = typer.Option(
            False, "--virtual", help="Attach a virtual PS4 pad first (headless demo)."
        ),
        window: Annotated[
            bool, typer.Option("--window/--no-window", help="Show the --test page in a window.")
        ] = True,
        screenshot: Annotated[Path | None, typer.Option(help="Save the --test page as PNG.")] = None,
        kinds: Annotated[
            bool, typer.Option("--kinds", help="Print the --device specs and what each needs, and stop.")
        ] = False,
    ) -> None:
        """List the game pads SDL sees and whether each matches the PS4 selection; optionally test one."""
        if kinds:
            for line in device_table_text():
                typer.echo(line)
            return
        cfg = shipped_protocol().human
        try:
            with _maybe_virtual(virtual) as pad:
                list_command(cfg.device, require or test)
                if test:
                    live_test(cfg, seconds, pad, window=window, screenshot=screenshot)
        except CoadaptError as exc:
            typer.echo(f"error: {exc}", err=True)
            raise typer.Exit(code=2) from None
