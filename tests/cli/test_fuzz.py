"""Fuzzing every command in-process: hypothesis draws CLI options and protocol, answers and force-script
files (most of them broken, some whole), runs the command through ``coadapt``'s entry point and holds
one of two outcomes:

- a clean refusal: a non-zero exit, every stderr line a one-line message (``error: ...`` or a protocol
  check's ``file: field: ...``), no traceback, and nothing written (the participant lock files under
  ``.locks/`` excepted: empty files, never data);
- a success whose outputs pass the readers (the recorded session, the run folder, the report).

Commands whose success costs minutes (``simulate``, ``power``, ``bench``, ``retrain`` from scratch) are
drawn with at least one option that must refuse, so they are fuzzed on their refusals only; a success
there fails the test by running past its budget. The whole test stays within a CI budget of 60 s.
"""

from __future__ import annotations

import json
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from coadapt_study.cli.app import main
from coadapt_study.protocol.loader import protocol_from_mapping
from coadapt_study.recording.readers import read_episodes, read_events, read_manifest, read_questionnaires
from coadapt_study.recording.records import RUN_CURVE_COLUMNS, RUN_SUMMARY_FILE
from tests.cli.conftest import written

TOKENS = [
    ".nan",
    ".inf",
    "-.inf",
    "1e-9",
    "1e400",
    '"0.3"',
    "'12'",
    "true",
    "null",
    "[]",
    "{}",
    "-1",
    "0",
    "x" * 30,
    "&a [1, 2]",
    "*a",
    "!!python/object:os.system x",
    "2024-13-45",
    "9" * 5000,
    "é",
]
GOOD_SETS = ["learning.ppo.n_epochs=2", "tasks.task1.reference_force_n=60", "learning.baseline.episodes.1=2"]
SETS = [
    "tasks.task1.reference_force_n=60",
    "tasks.task1.reference_force_n=abc",
    "learning.ppo.learning_rat=1",
    "learning.ppo.log_std_init=5",
    "scene.timestep_s=1e-9",
    "study.blocks.9.max_episodes=1",
    "x",
    "study.participant_id.pattern=.*",
    "learning.ppo.n_epochs=2",
    "tasks.task1.start_xy_m=[0.85, 0.85]",
    "learning.baseline.episodes.1=2",
    "=1",
    "study.consent.file=/etc/passwd",
]


def mutated_protocol(draw: Callable, text: str) -> str:
    lines = text.splitlines()
    kind = draw(st.sampled_from(["same", "dup", "drop", "token", "cut", "bytes"]))
    event(f"protocol: {kind}")
    at = draw(st.integers(0, len(lines) - 1))
    if kind == "dup":
        lines.insert(at, lines[at])
    elif kind == "drop":
        del lines[at]
    elif kind == "token":
        candidates = [i for i, ln in enumerate(lines) if ":" in ln and not ln.strip().startswith("#")]
        i = draw(st.sampled_from(candidates))
        key = lines[i].split(":", 1)[0]
        lines[i] = f"{key}: {draw(st.sampled_from(TOKENS))}"
    elif kind == "cut":
        return text[: draw(st.integers(0, len(text)))]
    elif kind == "bytes":
        lines.insert(at, draw(st.text(min_size=1, max_size=20)))
    return "\n".join(lines) + "\n"


ANSWER_VALUES = st.one_of(st.integers(-3, 9), st.sampled_from(["fine", "", "yes", None, [], {}, 3.5, True]))


@st.composite
def answers_text(draw: Callable) -> str:
    if draw(st.booleans()):
        doc: Any = {"consent": {"given": draw(st.sampled_from(["no", "no", "no", "yes", "maybe", 1, None]))}}
        if draw(st.booleans()):
            doc["pre"] = {
                draw(st.sampled_from(["prior_joystick_use", "age_band", "nope"])): draw(ANSWER_VALUES)
            }
        return yaml.safe_dump(doc)
    return draw(st.sampled_from(["", "[1, 2]", "consent: yes", "a: {b: 1}\na: 2", "pre: [1", "\xff"]))


@st.composite
def script_text(draw: Callable) -> str:
    header = draw(st.sampled_from(["t_s,force_n", "t_s,force_n,confirm", "time,force", "t_s"]))
    rows = draw(
        st.lists(
            st.tuples(
                st.sampled_from(["0", "0.5", "1", "-1", "nan", "x", ""]),
                st.sampled_from(["30", "-5", "250", "inf", "abc", ""]),
            ),
            max_size=3,
        )
    )
    return header + "\n" + "".join(f"{t},{f}\n" for t, f in rows)


def _file(root: Path, name: str, text: str) -> Path:
    path = root / name
    path.write_bytes(text.encode("utf-8", errors="surrogateescape"))
    return path


@st.composite
def run_command(draw: Callable, world: dict[str, Any], root: Path, protocol: Path, sets: list[str],
                kind: str) -> list[str]:  # fmt: skip
    """``coadapt run``: a session (every option well-formed, consent given), a refused consent (the
    session's start-up checks passed or not), or each option drawn from good and bad values."""
    script = _file(root, "force.csv", draw(script_text()))
    if kind in ("session", "no-consent", "files"):
        consent = "yes" if kind == "session" else "no"
        text = yaml.safe_dump({"consent": {"given": consent}, **world["answers"]})
        steady = _file(root, "steady.csv", "t_s,force_n\n0,35\n")
        device = draw(st.sampled_from(["synthetic", f"scripted:{steady}"]))
        if kind == "files":  # the options whole, the answers file and the force script drawn
            text = draw(answers_text())
            device = draw(st.sampled_from([f"scripted:{script}", f"scripted:{steady}", "synthetic"]))
        args = ["run", "--participant", "P01", "--protocol", str(protocol), "--data", str(root / "d"),
                "--task", "1", "--no-display", "--answers", str(_file(root, "answers.yaml", text)),
                "--device", device]  # fmt: skip
        return args + draw(st.sampled_from([[], ["--seed", "7"]])) + sets
    answers = _file(root, "answers.yaml", draw(answers_text()))
    participants = ["P01", "P01", "P1", "../P01", "P01/x", "", "P999", "P1000", "Ｐ01", "P0\x00"]
    args = [
        "run",
        "--participant",
        draw(st.sampled_from(participants)),
        "--protocol",
        str(protocol),
        "--no-display",
        "--answers",
        str(answers),
        "--data",
        str(root / draw(st.sampled_from(["d", "p.yaml"]))),
    ]
    devices = ["synthetic", f"scripted:{script}", "synthetic:nobody", "ps4", "keyboard", "bogus",
               "scripted:/nonexistent.csv"]  # fmt: skip
    args += ["--device", draw(st.sampled_from(devices))]
    args += ["--task", draw(st.sampled_from(["1", "1", "0", "4", "x", str(2**70)]))]
    if draw(st.booleans()):
        args += ["--seed", draw(st.sampled_from(["0", "7", "-1", str(2**32), str(2**70), "abc"]))]
    if draw(st.booleans()):
        args += ["--resume"]
    if draw(st.booleans()):
        args += ["--screenshot", str(root / draw(st.sampled_from(["shot.txt", "shot.png"])))]
    return args + sets


@st.composite
def command(draw: Callable, world: dict[str, Any], root: Path, kind: str) -> tuple[str, list[str]]:
    """A command line of ``kind`` (a command, or for ``run``: a whole session, a refused consent, or options
    drawn from good and bad values), with its input files written under ``root``."""
    name = "run" if kind in ("session", "no-consent", "files") else kind
    good = kind in ("session", "files") or draw(st.booleans())
    protocol = world["protocol"] if good else _file(root, "p.yaml", mutated_protocol(draw, world["text"]))
    if not good:
        (root / "consent-v1.md").write_text((world["protocol"].parent / "consent-v1.md").read_text())
    sets: list[str] = []
    for item in draw(
        st.lists(
            st.sampled_from(GOOD_SETS if kind in ("session", "files") else SETS), max_size=2, unique=True
        )
    ):
        sets += ["--set", item]
    if name == "run":
        return name, draw(run_command(world, root, protocol, sets, kind))
    if name == "check":
        args = [
            "protocol",
            "check",
            str(draw(st.sampled_from([protocol, protocol, root, root / "nope.yaml"]))),
        ]
        return name, args + (["--show"] if draw(st.booleans()) else []) + sets
    if name == "schema":
        return name, ["protocol", "schema"]
    if name == "analyze":
        (root / "empty").mkdir(exist_ok=True)
        data = draw(
            st.sampled_from([world["cohort"].data, world["cohort"].data, root / "empty", root / "nope"])
        )
        out = draw(st.sampled_from([root / "out", root / "out", data]))
        return name, [
            "analyze",
            "--data",
            str(data),
            "--baseline",
            str(world["cohort"].baseline),
            "--out",
            str(out),
        ]
    if name == "baseline":
        args = ["baseline", "--protocol", str(protocol), "--out", str(root / "run"), "--json"]
        args += [
            "--task",
            draw(st.sampled_from(["1", "1", "9"])),
            "--episodes",
            draw(st.sampled_from(["1", "1", "0"])),
        ]
        seeds = [
            ["--seed", "0"],
            ["--seed", "0"],
            ["--seed", str(2**40)],
            ["--seeds", "0,x"],
            ["--seeds", "0,0"],
        ]
        args += draw(st.sampled_from(seeds))
        return name, args + sets
    bad = {
        "retrain": [
            ["--participant", "P09"],
            ["--participant", "../x"],
            ["--seed", "-1", "--participant", "P01"],
            ["--participant", "P01", "--data", str(root / "p.yaml")],
            ["--participant", "P01"],
        ],
        "simulate": [
            ["--cohort", "0"],
            ["--cohort", "1000"],
            ["--seed", "-1"],
            ["--workers", "0"],
            ["--arms", "bogus"],
            ["--set", "tasks.task1.reference_force_n=60"],
            ["--seeds", "0"],
        ],
        "power": [
            ["--pool", "0", "--n", "5"],
            ["--pool", "1", "--n", "x"],
            ["--pool", "1", "--n", "1"],
            ["--pool", "600", "--n", "5"],
            ["--pool", "1", "--n", "5", "--resamples", "0"],
        ],
        "demo": [
            ["--device", "bogus"],
            ["--task", "7"],
            ["--device", "keyboard", "--no-display"],
            ["--screenshot", str(root / "x.txt")],
        ],
        "devices": [["--test", "--no-window"], ["--require"], ["--seconds", "-1"]],
        "bench": [
            ["train", "--episodes", "1"],
            ["loop", "--episodes", "0"],
            ["simulate", "--cohort", "0"],
            ["control", "--batches", "1"],
            ["bogus"],
        ],
    }[name]
    args = [name, *draw(st.sampled_from(bad))]
    if name in ("retrain", "simulate", "power", "demo"):
        args += ["--protocol", str(protocol)]
    if name in ("retrain", "simulate") and "--data" not in args:
        args += ["--data" if name == "retrain" else "--out", str(root / "d")]
    if name == "power":
        args += ["--out", str(root / "pw")]
    if name == "retrain":
        args += ["--task", draw(st.sampled_from(["1", "5"]))]
        (root / "d" / "P01" / "models").mkdir(parents=True, exist_ok=True)  # a folder without a session
    return name, args


def check_outputs(name: str, args: list[str], stdout: str, root: Path, world: dict[str, Any]) -> None:
    """A success's outputs pass the readers."""
    if name == "check":
        if "--show" in args:
            shown = yaml.safe_load(stdout)
            protocol_from_mapping(shown, "shown", Path(args[2]).parent)
        else:
            assert stdout.strip() == "ok"
    elif name == "schema":
        assert json.loads(stdout)["title"] == "Protocol"
    elif name == "run":
        folder = Path(args[args.index("--data") + 1]) / args[args.index("--participant") + 1]
        read_manifest(folder)
        assert len(read_episodes(folder)) >= 2  # a human episode and the test
        read_events(folder)
        read_questionnaires(folder)
    elif name == "analyze":
        out = Path(args[args.index("--out") + 1])
        assert (out / "report.md").is_file() and (out / "issues.csv").is_file()
    elif name == "baseline":
        summary = json.loads(stdout)["runs"][0]
        run = Path(summary["out"])
        assert json.loads((run / RUN_SUMMARY_FILE).read_text())["episodes"] == summary["episodes"]
        assert (run / "learning_curve.csv").read_text().splitlines()[0] == ",".join(RUN_CURVE_COLUMNS)
    elif name == "devices":
        pass
    else:
        pytest.fail(f"{name} {args} succeeded: the fuzzer draws only refusals for it")


#: Examples per kind: a session runs an episode and its test (seconds each); refusals take milliseconds.
EXAMPLES = {
    "session": 2, "no-consent": 5, "files": 8, "run": 8, "check": 8, "schema": 1, "analyze": 2, "baseline": 6,
    "retrain": 4, "simulate": 4, "power": 4, "demo": 3, "devices": 3, "bench": 3,
}  # fmt: skip


@pytest.mark.parametrize("kind", list(EXAMPLES))
def test_every_command_refuses_cleanly_or_succeeds_with_readable_outputs(world, capsys, kind) -> None:
    @settings(max_examples=EXAMPLES[kind], deadline=None, suppress_health_check=list(HealthCheck),
              derandomize=True, database=None)  # fmt: skip
    @given(data=st.data())
    def fuzz(data: st.DataObject) -> None:
        with tempfile.TemporaryDirectory(prefix="coadapt-fuzz-") as tmp:
            root = Path(tmp)
            name, args = data.draw(command(world, root, kind))
            capsys.readouterr()
            before = written(root)
            code = main(args)
            out, err = capsys.readouterr()
            assert "Traceback" not in out + err, (args, err)
            if code == 0:
                event(f"{name}: success")
                check_outputs(name, args, out, root, world)
                return
            event(f"{name}: refused")
            lines = err.strip().splitlines()
            assert lines, (args, out)
            for line in lines:
                assert line.startswith("error: ") or ": " in line, (args, line)
                assert len(line) < 600, (args, line)
            assert written(root) == before, (args, err)

    fuzz()
