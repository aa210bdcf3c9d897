"""The protocol's JSON Schema: generated from the models, committed beside the protocols, named by their
first line, described field by field, and never accepting what `protocol check` refuses."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from typing import Any

import jsonschema
import pytest
import yaml
from typer.testing import CliRunner

from coadapt_study.cli.app import app
from coadapt_study.protocol.json_schema import (
    SCHEMA_FILE_NAME,
    protocol_json_schema,
    protocol_json_schema_text,
)
from coadapt_study.protocol.loader import default_protocol_path, repo_protocols_dir

PACKAGE_PROTOCOLS = Path(__file__).resolve().parents[2] / "coadapt_study" / "data" / "protocols"
SHIPPED = ["coadaptation.yaml", "coadaptation-easy.yaml"]


def _json_form(data: Any) -> Any:
    """The parsed YAML as an editor's JSON view of it (mapping keys are strings; NaN stays NaN)."""
    return json.loads(json.dumps(data))


def test_the_committed_schema_is_the_generated_one() -> None:
    committed = (repo_protocols_dir() / SCHEMA_FILE_NAME).read_text(encoding="utf-8")
    assert committed == protocol_json_schema_text(), (
        "run: coadapt protocol schema > protocols/" + SCHEMA_FILE_NAME
    )
    printed = CliRunner().invoke(app, ["protocol", "schema"])
    assert printed.exit_code == 0 and printed.stdout == committed


def test_every_protocol_field_has_a_description() -> None:
    schema = protocol_json_schema()
    missing = [
        f"{model}.{name}"
        for model, definition in [("Protocol", schema), *schema["$defs"].items()]
        for name, prop in definition.get("properties", {}).items()
        if not str(prop.get("description", "")).strip()
    ]
    assert missing == []
    assert len(schema["$defs"]) > 30  # every section is in it


@pytest.mark.parametrize("folder", [repo_protocols_dir(), PACKAGE_PROTOCOLS])
@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_protocols_name_the_schema_and_pass_it(folder: Path, name: str) -> None:
    text = (folder / name).read_text(encoding="utf-8")
    assert text.splitlines()[0] == f"# yaml-language-server: $schema={SCHEMA_FILE_NAME}"
    assert (folder / SCHEMA_FILE_NAME).is_file()
    jsonschema.validate(_json_form(yaml.safe_load(text)), protocol_json_schema())


def _set(data: dict, path: tuple, value: Any) -> None:
    for key in path[:-1]:
        data = data[key]
    if value is _DELETE:
        del data[path[-1]]
    else:
        data[path[-1]] = value


_DELETE = object()

MUTATIONS = [
    (("scene", "timestep_s"), math.nan),
    (("learning", "ppo", "learning_rate"), math.inf),
    (("learning", "ppo", "learning_rate"), "0.0003"),
    (("learning", "ppo", "learning_rate"), _DELETE),
    (("study",), _DELETE),
    (("scene", "timestep_s"), 1e-9),
    (("learning", "ppo", "batch_size"), True),
    (("human", "feedback", "sigma_w"), -1.0),
    (("controller", "stifness"), {}),
    (("study", "blocks", 0, "task"), 4),
    (("learning", "baseline", "episodes"), {4: 10}),
    (("study", "participant_id", "pattern"), "x" * 300),
    (("robot", "torque_limits_nm"), [87, 87, 87]),
]


@pytest.mark.parametrize(("path", "value"), MUTATIONS)
def test_a_protocol_the_schema_refuses_is_refused_by_the_check(
    tmp_path: Path, path: tuple, value: Any
) -> None:
    """Each mutation is refused by `protocol check`, and by the schema too, except NaN: every JSON Schema
    bound is a comparison, which NaN passes (JSON has no NaN to forbid), so only the check sees it."""
    data = yaml.safe_load(default_protocol_path().read_text())
    bad = copy.deepcopy(data)
    _set(bad, path, value)
    schema_refuses = not jsonschema.Draft202012Validator(protocol_json_schema()).is_valid(_json_form(bad))
    is_nan = isinstance(value, float) and math.isnan(value)
    assert schema_refuses != is_nan
    out = tmp_path / "bad.yaml"
    out.write_text(yaml.safe_dump(bad, sort_keys=False))
    (tmp_path / "consent-v1.md").write_text((default_protocol_path().parent / "consent-v1.md").read_text())
    result = CliRunner().invoke(app, ["protocol", "check", str(out)])
    assert result.exit_code == 2 and result.stdout == ""
    assert result.stderr and all(line.startswith(str(out) + ": ") for line in result.stderr.splitlines())
