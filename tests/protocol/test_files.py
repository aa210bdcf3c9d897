"""Bounded reads and the strict YAML loader: duplicate keys, alias bombs, nesting, odd files."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from coadapt_study.errors import DeviceError, ProtocolError
from coadapt_study.protocol.files import (
    MAX_YAML_DEPTH,
    MAX_YAML_NODES,
    load_yaml_file,
    parse_yaml,
    read_bounded_text,
    resolve_inside,
)
from coadapt_study.protocol.loader import default_protocol_path, load_protocol


def test_a_key_given_twice_is_refused_naming_file_line_and_key(tmp_path: Path) -> None:
    text = default_protocol_path().read_text()
    marker = "  timestep_s: 0.001"
    assert marker in text
    bad = tmp_path / "twice.yaml"
    bad.write_text(text.replace(marker, marker + "\n  timestep_s: 0.002", 1))
    (tmp_path / "consent-v1.md").write_text("consent")
    line = text[: text.index(marker)].count("\n") + 2
    with pytest.raises(ProtocolError) as err:
        load_protocol(bad)
    message = str(err.value)
    assert message == (
        f"{bad}: line {line}: invalid YAML: duplicate key 'timestep_s' (first given on line {line - 1})"
    )


def test_a_merge_key_may_still_be_overridden() -> None:
    assert parse_yaml("b: &b {k: 1, j: 2}\nc:\n  <<: *b\n  k: 3\n", "x") == {
        "b": {"k": 1, "j": 2},
        "c": {"k": 3, "j": 2},
    }


def test_an_alias_bomb_is_refused_before_anything_walks_it() -> None:
    levels = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    levels += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, 9)]  # 10^9 nodes
    t0 = time.perf_counter()
    with pytest.raises(ProtocolError, match=f"expands to more than {MAX_YAML_NODES} nodes"):
        parse_yaml("\n".join(levels), "bomb.yaml")
    assert time.perf_counter() - t0 < 2.0


def test_shared_anchors_within_the_limit_are_fine() -> None:
    assert parse_yaml("a: &a [1, 2]\nb: *a\nc: *a\n", "x") == {"a": [1, 2], "b": [1, 2], "c": [1, 2]}


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[" * 1000 + "]" * 1000, f"nested deeper than {MAX_YAML_DEPTH} levels"),
        ("a: &x [*x]", "recursive alias"),
        ("a: " + "9" * 5000, "invalid YAML value: Exceeds the limit"),
        ("d: !!timestamp 2024-13-45", "could not determine a constructor for the tag"),
        ("d: !!binary aGVsbG8=", "could not determine a constructor for the tag"),
        ("mass_kg: 5e-324", "the number 5e-324 is subnormal"),
        ("a: 1e400", "the number 1e400 overflows to infinity"),
        ("a: 1e-400", "the number 1e-400 underflows to 0"),
        ("!!python/object:os.system x", "could not determine a constructor"),
        ("a: [1, 2", "invalid YAML"),
    ],
)
def test_hostile_yaml_is_one_line(text: str, message: str) -> None:
    with pytest.raises(ProtocolError) as err:
        parse_yaml(text, "f.yaml")
    assert message in str(err.value) and "\n" not in str(err.value)
    assert str(err.value).startswith("f.yaml:")


def test_plain_scalars_are_read_as_written_by_yaml_1_2s_core_schema() -> None:
    # YAML 1.1 (PyYAML's SafeLoader) read 010 as octal 8, 1:30 as sexagesimal 90, yes as True, a date
    # as a date
    assert parse_yaml("a: 010\nb: 1:30\nc: yes\nd: 2024-13-45\ne: 0o10\nf: 0x1f\ng: on\nh: 1_000\n", "x") == {
        "a": 10, "b": "1:30", "c": "yes", "d": "2024-13-45", "e": 8, "f": 31, "g": "on", "h": "1_000",
    }  # fmt: skip
    assert parse_yaml("[true, False, null, ~, .inf, -.inf, 2.5, .5]", "x")[:7] == [
        True, False, None, None, float("inf"), float("-inf"), 2.5,
    ]  # fmt: skip


def test_exponent_numbers_are_floats_as_in_yaml_1_2() -> None:
    assert parse_yaml("a: 1e-9\nb: 3E4\nc: 2.0e-5\nd: 12\ne: 1e\n", "x") == {
        "a": 1e-9,
        "b": 3e4,
        "c": 2e-5,
        "d": 12,
        "e": "1e",
    }


def test_a_directory_is_named_as_a_directory(tmp_path: Path) -> None:
    with pytest.raises(ProtocolError, match=r": is a directory, not a protocol file$"):
        load_protocol(tmp_path)


def test_a_fifo_or_device_is_refused_without_reading_it(tmp_path: Path) -> None:
    fifo = tmp_path / "p.yaml"
    os.mkfifo(fifo)
    t0 = time.perf_counter()
    with pytest.raises(ProtocolError, match="not a regular file"):
        load_protocol(fifo)
    with pytest.raises(DeviceError, match="not a regular file"):
        read_bounded_text("/dev/zero", limit=10, what="force script", error=DeviceError)
    assert time.perf_counter() - t0 < 1.0


def test_a_file_over_its_cap_is_refused_before_parsing(tmp_path: Path) -> None:
    big = tmp_path / "big.yaml"
    big.write_text("a: " + "x" * 2000)
    with pytest.raises(ProtocolError, match="2003 bytes, over the answers file limit of 1000 bytes"):
        load_yaml_file(big, limit=1000, what="answers file")
    assert load_yaml_file(big, limit=4000, what="answers file") == {"a": "x" * 2000}


def test_a_missing_or_not_utf8_file_is_one_line(tmp_path: Path) -> None:
    with pytest.raises(ProtocolError, match=r"nope\.yaml: protocol file not found"):
        load_protocol(tmp_path / "nope.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_bytes(b"a: \xff\n")
    with pytest.raises(ProtocolError, match=r"bad.yaml: protocol file is not UTF-8 text \(byte 3"):
        load_protocol(bad)


def test_a_path_named_by_a_protocol_stays_in_its_folder(tmp_path: Path) -> None:
    (tmp_path / "sub").mkdir()
    assert resolve_inside(tmp_path, "sub/x.md", "f") == (tmp_path / "sub" / "x.md").resolve()
    for name in ("/etc/passwd", "../x.md", "sub/../../x.md"):
        with pytest.raises(ValueError, match="outside the protocol's folder"):
            resolve_inside(tmp_path, name, "consent file")
    (tmp_path / "link.md").symlink_to("/etc/passwd")
    with pytest.raises(ValueError, match="resolves to /etc/passwd"):
        resolve_inside(tmp_path, "link.md", "consent file")
