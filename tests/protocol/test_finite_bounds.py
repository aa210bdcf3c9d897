"""No NaN, no infinity, no absurd magnitude anywhere in a protocol; and whatever `protocol check`
accepts runs a one-episode session without a traceback (a property test over the shipped protocol)."""

from __future__ import annotations

import contextlib
import copy
import math
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from coadapt_study.errors import CoadaptError, ProtocolError
from coadapt_study.protocol.loader import protocol_from_mapping
from coadapt_study.study.session.run import SessionOptions, run_session
from coadapt_study.study.terminal import Terminal
from coadapt_study.testing.protocols import write_short_protocol


def _set(data: dict, path: tuple, value: Any) -> None:
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value


@pytest.fixture(scope="module")
def shipped(tmp_path_factory) -> tuple[dict, Path]:
    folder = tmp_path_factory.mktemp("protocols")
    path = write_short_protocol(folder, episodes=(1, 1, 1), duration_s=1.0)
    data = yaml.safe_load(path.read_text())
    protocol_from_mapping(data, source=str(path), base_dir=folder)  # the unperturbed protocol is valid
    return data, folder


@pytest.mark.parametrize(
    ("path", "value"),
    [
        (("learning", "ppo", "learning_rate"), math.inf),
        (("learning", "reward", "band_mu_offset_n"), math.nan),
        (("scene", "surface", "center_xy_m"), [math.nan, 0.0]),
        (("robot", "torque_limits_nm"), [math.nan, 87, 87, 87, 12, 12, 12]),
        (("learning", "agent_rate_hz"), 1e-300),
        (("human", "device", "force_max_n"), 1e308),
        (("tasks", "task2", "period_s"), math.inf),
        (("human", "feedback", "sigma_w"), math.inf),
        (("controller", "null_space", "elbow_min_height_m"), math.nan),
        (("human", "feedback", "mu"), math.nan),
        (("learning", "agent_rate_hz"), 30.0),  # 33.3 ms is not a whole number of 1 ms steps
        (("tasks", "task1", "ramp_s"), 5.0),  # longer than the episode
        (("robot", "torque_limits_nm"), [200, 87, 87, 87, 12, 12, 12]),  # above the Panda's rating
        (("tasks", "task1", "reference_force_n"), True),  # a truth value is not 1 N
    ],
)
def test_nan_inf_and_absurd_values_are_refused_naming_the_field(shipped, path, value) -> None:
    data, folder = shipped
    bad = copy.deepcopy(data)
    _set(bad, path, value)
    with pytest.raises(ProtocolError) as err:
        protocol_from_mapping(bad, source="p.yaml", base_dir=folder)
    message = str(err.value)
    assert message.startswith("p.yaml: ")
    assert path[-1] in message or "agent_rate_hz" in message


def _numeric_leaves(node: Any, prefix: tuple = ()) -> list[tuple]:
    """Paths of every number (not bool) in the protocol's numeric sections (the study section holds
    texts and ids; its numbers are episode limits and caps, also included)."""
    out: list[tuple] = []
    if isinstance(node, dict):
        for k, v in node.items():
            out += _numeric_leaves(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _numeric_leaves(v, (*prefix, i))
    elif isinstance(node, int | float) and not isinstance(node, bool):
        out.append(prefix)
    return out


def _get(data: dict, path: tuple) -> Any:
    for key in path:
        data = data[key]
    return data


PERTURBATIONS = st.one_of(
    st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -1.0, 1e308, 1e-300]),
    st.floats(min_value=0.1, max_value=10.0).map(lambda f: ("scale", f)),
)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_every_protocol_that_passes_the_check_runs_a_session_without_a_traceback(
    shipped, tmp_path, data
) -> None:
    base, folder = shipped
    leaves = [p for p in _numeric_leaves(base) if p[0] != "name" and p[:2] != ("study", "retrain")]
    protocol = copy.deepcopy(base)
    for path in data.draw(st.lists(st.sampled_from(leaves), min_size=1, max_size=3, unique=True)):
        change = data.draw(PERTURBATIONS)
        old = _get(protocol, path)
        new = old * change[1] if isinstance(change, tuple) else change
        _set(protocol, path, round(new) if isinstance(old, int) and math.isfinite(new) else new)
    try:
        protocol_from_mapping(protocol, source="p.yaml", base_dir=folder)
    except ProtocolError as exc:
        assert "\n" not in str(exc) or all(line.startswith("p.yaml: ") for line in str(exc).splitlines())
        return
    out = folder / f"accepted-{abs(hash(str(protocol))) % 10**8}.yaml"
    out.write_text(yaml.safe_dump(protocol, sort_keys=False))
    opts = SessionOptions(participant="P01", task=1, protocol_path=out, device="synthetic",
                          data=tmp_path / f"d{abs(hash(str(protocol))) % 10**8}")  # fmt: skip
    # a one-line refusal (a CoadaptError, e.g. a controller that cannot hold the task) is fine; any other
    # exception is a traceback and fails the test
    with contextlib.suppress(CoadaptError):
        run_session(opts, Terminal(echo=False))
