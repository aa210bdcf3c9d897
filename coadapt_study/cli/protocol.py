"""``coadapt protocol check FILE`` and ``coadapt protocol schema``: validate a protocol, print its schema."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer
import yaml

from coadapt_study.cli.common import EXIT_ERROR, SetOpt, protocol_source
from coadapt_study.errors import ProtocolError
from coadapt_study.protocol.json_schema import protocol_json_schema_text


class _ShowDumper(yaml.SafeDumper):
    """Block mappings, with lists of numbers or words on one line each (``torque_limits_nm: [87.0, ...]``),
    as a protocol is written by hand."""


_ShowDumper.add_representer(
    list,
    lambda dumper, data: dumper.represent_sequence(
        "tag:yaml.org,2002:seq", data, flow_style=not any(isinstance(v, dict | list) for v in data)
    ),
)


def _plain(value: Any) -> Any:
    """A protocol dump as YAML writes it back: tuples as lists, paths as text (mapping keys kept as they
    are, so ``baseline.episodes`` stays keyed by task number and the shown text is a valid protocol)."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return str(value) if isinstance(value, Path) else value


def register(app: typer.Typer) -> None:
    """Add the ``protocol`` command group to ``app``."""
    group = typer.Typer(
        no_args_is_help=True,
        help="Protocol files: validate them, print their JSON Schema.",
        epilog="Example: coadapt protocol check protocols/coadaptation.yaml",
    )

    @group.command("check", epilog="Example: coadapt protocol check protocols/coadaptation.yaml --show")
    def check(
        file: Annotated[Path, typer.Argument(help="Protocol YAML file.")],
        show: Annotated[
            bool, typer.Option("--show", help="Print the effective values (defaults and --set included).")
        ] = False,
        sets: SetOpt = None,
    ) -> None:
        """Print "ok" (or the effective protocol with --show), or one line per error with the field's
        location and the bad value. Accepts exactly what `coadapt run` accepts."""
        # imports mujoco and pinocchio: --help stays fast
        from coadapt_study.study.session.startup import check_protocol

        source = protocol_source(file, sets)
        try:
            checked = check_protocol(source)
        except ProtocolError as exc:
            for line in str(exc).splitlines():
                typer.echo(line, err=True)
            raise typer.Exit(EXIT_ERROR) from None
        if show:
            values = _plain(checked.protocol.model_dump())
            typer.echo(yaml.dump(values, Dumper=_ShowDumper, sort_keys=False, allow_unicode=True), nl=False)
        else:
            typer.echo("ok")

    @group.command("schema", epilog="Example: coadapt protocol schema > coadaptation.schema.json")
    def schema() -> None:
        """Print the protocol's JSON Schema (draft 2020-12), generated from the validating models."""

        typer.echo(protocol_json_schema_text(), nl=False)

    app.add_typer(group, name="protocol")
