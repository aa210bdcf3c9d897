"""The options ``compare`` and ``sweep`` share: declared once, the same in both commands, parsed alike."""

from __future__ import annotations

import pytest
import typer

from coadapt_study.cli.app import build_app, main
from coadapt_study.cli.arm_options import ARM_RUN_OPTIONS


def _params(name: str) -> dict[str, object]:
    command = typer.main.get_command(build_app()).commands[name]
    return {p.name: p for p in command.params}


def test_both_commands_take_every_shared_option_and_their_own():
    shared = [name for name, _, _ in ARM_RUN_OPTIONS]
    compare, sweep = _params("compare"), _params("sweep")
    assert set(shared) <= set(compare) and set(shared) <= set(sweep)
    assert set(compare) - set(shared) == {"tensorboard"} and set(sweep) - set(shared) == {"grid"}
    for name in shared:  # one declaration: the same option, help and default in both
        a, b = compare[name], sweep[name]
        assert (a.opts, a.help, a.default, a.required) == (b.opts, b.help, b.default, b.required), name


@pytest.mark.parametrize(
    "extra", [["compare"], ["sweep", "--grid", "learning.ppo.n_epochs=2,3"]], ids=["compare", "sweep"]
)
@pytest.mark.parametrize(
    ("option", "value", "message"),
    [("--task", "4", "--task: '4' is not a task"), ("--arms", "bogus", "--arms: unknown arm(s) bogus")],
)
def test_both_commands_refuse_a_bad_shared_option_in_one_line_before_writing(
    tmp_path, capsys, extra, option, value, message
):
    args = {"--task": "1", "--arms": "ppo_only"} | {option: value}
    out = tmp_path / "out"
    argv = [*extra, *(x for kv in args.items() for x in kv), "--units", "1", "--cap", "1", "--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith(f"error: {message}")
    assert not out.exists()
