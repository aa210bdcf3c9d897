"""`coadapt protocol check` and `coadapt run` accept exactly the same protocols (one check,
study/session/startup.py), and a refusal writes nothing."""

from __future__ import annotations

import copy
import math
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from coadapt_study.cli.app import main
from coadapt_study.errors import ProtocolError
from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.study.session.startup import check_protocol
from coadapt_study.testing.protocols import write_short_protocol

LOCKS = ".locks"


def written(root: Path) -> list[str]:
    """Every file under ``root`` except the participant lock files (empty, never data)."""
    if not root.exists():
        return []
    return sorted(str(p.relative_to(root)) for p in root.rglob("*") if p.is_file() and p.parent.name != LOCKS)


@pytest.fixture(scope="module")
def base(tmp_path_factory) -> tuple[dict, Path]:
    folder = tmp_path_factory.mktemp("protocols")
    path = write_short_protocol(folder, episodes=(1, 1, 1), duration_s=1.0)
    (folder / "no.yaml").write_text("consent:\n  given: 'no'\n")
    return yaml.safe_load(path.read_text()), folder


def _verdicts(protocol: Path, data: Path, answers: Path, capsys) -> tuple[int, int, str]:
    check = main(["protocol", "check", str(protocol)])
    checked = capsys.readouterr()
    run = main(["run", "--participant", "P01", "--task", "1", "--protocol", str(protocol),
                "--data", str(data), "--answers", str(answers), "--no-display"])  # fmt: skip
    ran = capsys.readouterr()
    assert "Traceback" not in checked.err + ran.err
    return check, run, ran.err


def test_an_unreachable_start_is_refused_by_both_before_consent(base, tmp_path, capsys) -> None:
    data, folder = base
    bad = copy.deepcopy(data)
    bad["tasks"]["task2"]["start_xy_m"] = [0.85, 0.85]
    path = folder / "unreachable.yaml"
    path.write_text(yaml.safe_dump(bad, sort_keys=False))
    with pytest.raises(ProtocolError, match=r"tasks\.task2\.start_xy_m: the arm cannot place the tool"):
        check_protocol(ProtocolSource.of(path))
    check, run, err = _verdicts(path, tmp_path / "d", folder / "no.yaml", capsys)
    assert (check, run) == (2, 2) and "tasks.task2.start_xy_m" in err
    assert written(tmp_path / "d") == []


def _leaves(node: Any, prefix: tuple = ()) -> list[tuple]:
    out: list[tuple] = []
    if isinstance(node, dict):
        for k, v in node.items():
            out += _leaves(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _leaves(v, (*prefix, i))
    else:
        out.append(prefix)
    return out


def _set(data: Any, path: tuple, value: Any) -> None:
    for key in path[:-1]:
        data = data[key]
    if value is _DROP:
        del data[path[-1]]
    else:
        data[path[-1]] = value


_DROP = object()
VALUES = st.one_of(
    st.sampled_from([math.nan, math.inf, 0.0, -1.0, 1e308, 1e-300, True, None, "0.5", "", [], {}, _DROP]),
    st.floats(min_value=0.1, max_value=10.0).map(lambda f: ("scale", f)),
)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_check_and_run_accept_exactly_the_same_protocols(base, tmp_path, capsys, data) -> None:
    shipped, folder = base
    protocol = copy.deepcopy(shipped)
    leaves = [p for p in _leaves(shipped) if p[0] not in ("name", "version")]
    for path in data.draw(st.lists(st.sampled_from(leaves), min_size=1, max_size=2, unique=True)):
        change = data.draw(VALUES)
        old = shipped
        for key in path:
            old = old[key]
        if isinstance(change, tuple):
            if isinstance(old, bool) or not isinstance(old, int | float):
                continue
            change = round(old * change[1]) if isinstance(old, int) else old * change[1]
        try:
            _set(protocol, path, change)
        except (KeyError, IndexError, TypeError):
            continue  # an earlier change removed the parent
    out = folder / f"m{abs(hash(repr(protocol))) % 10**9}.yaml"
    out.write_text(yaml.safe_dump(protocol, sort_keys=False))
    root = tmp_path / f"d{abs(hash(repr(protocol))) % 10**9}"
    check, run, err = _verdicts(out, root, folder / "no.yaml", capsys)
    event("accepted" if check == 0 else "refused")
    assert check in (0, 2) and run in (2, 3)
    assert (check == 0) == (run == 3), err  # 3: every start-up check passed, consent refused
    assert written(root) == []
