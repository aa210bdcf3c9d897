"""Protocol loading and validation, including `coadapt protocol check`."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from pydantic import ValidationError
from typer.testing import CliRunner

from coadapt_study.cli.app import app
from coadapt_study.errors import ProtocolError
from coadapt_study.protocol import default_protocol_path, load_protocol


def _write(tmp_path: Path, mutate) -> Path:
    data = yaml.safe_load(default_protocol_path().read_text())
    mutate(data)
    out = tmp_path / "p.yaml"
    out.write_text(yaml.safe_dump(data))
    # the consent file is referenced relative to the protocol
    (tmp_path / "consent-v1.md").write_text((default_protocol_path().parent / "consent-v1.md").read_text())
    return out


def test_the_shipped_protocol_is_valid_and_frozen():
    p = load_protocol()
    assert p.tasks.task1.kind == "static"
    assert p.study is not None and [b.max_episodes for b in p.study.blocks] == [10, 15, 20]
    with pytest.raises(ValidationError):
        p.scene.timestep_s = 0.002  # type: ignore[misc]


@pytest.mark.parametrize(
    "path",
    [("learning", "ppo", "learning_rate"), ("study",), ("scene", "timestep_s"), ("human", "feedback", "mu"),
     ("study", "assignment", "seed"), ("tasks", "task2", "amplitude_m"), ("name",)],
)  # fmt: skip
def test_a_study_defining_field_left_out_is_refused_naming_it(tmp_path, path):
    def drop(d):
        node = d
        for key in path[:-1]:
            node = node[key]
        del node[path[-1]]

    with pytest.raises(ProtocolError) as err:
        load_protocol(_write(tmp_path, drop))
    message = str(err.value)
    assert "\n" not in message and "required" in message
    assert f"{'.'.join(path)}: required field missing" in message or (
        f"{'.'.join(path[:-1])}: {path[-1]} is required" in message
    )


def test_bad_value_is_refused_naming_the_field_and_value(tmp_path):
    path = _write(tmp_path, lambda d: d["scene"].__setitem__("timestep_s", -0.001))
    with pytest.raises(ProtocolError) as err:
        load_protocol(path)
    msg = str(err.value)
    assert "scene.timestep_s" in msg and "-0.001" in msg and str(path) in msg


def test_unknown_field_is_refused(tmp_path):
    path = _write(tmp_path, lambda d: d["controller"].__setitem__("stifness", {}))
    with pytest.raises(ProtocolError, match=r"controller\.stifness"):
        load_protocol(path)


def test_cli_check_prints_ok_or_one_line_per_error(tmp_path):
    runner = CliRunner()
    ok = runner.invoke(app, ["protocol", "check", str(default_protocol_path())])
    assert ok.exit_code == 0 and ok.stdout.strip() == "ok"

    def two_errors(d):
        d["tasks"]["task2"]["amplitude_m"] = 0.0
        d["robot"]["torque_limits_nm"] = [87, 87, 87, 87, 12, 12]

    bad = runner.invoke(app, ["protocol", "check", str(_write(tmp_path, two_errors))])
    assert bad.exit_code == 2
    lines = [ln for ln in bad.stderr.splitlines() if ln.strip()]
    assert len(lines) == 2
    assert any("robot.torque_limits_nm" in ln for ln in lines)
    assert any("tasks.task2" in ln and "amplitude_m" in ln for ln in lines)


def test_missing_file_is_one_line(tmp_path):
    res = CliRunner().invoke(app, ["protocol", "check", str(tmp_path / "nope.yaml")])
    assert res.exit_code == 2 and "nope.yaml" in res.stderr and "not found" in res.stderr
