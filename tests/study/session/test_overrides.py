"""`coadapt run --set`: the overrides reach the session, the manifest records them with the resulting
protocol's SHA-256, and a resumed session with other overrides is refused like a changed protocol."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from coadapt_study.cli.app import app, main
from coadapt_study.protocol.source import ProtocolSource
from coadapt_study.recording.readers import read_episodes, read_manifest
from coadapt_study.seeds import SESSION_SEED_MAX
from coadapt_study.testing.protocols import write_scripted_device, write_short_protocol

runner = CliRunner()


def test_overrides_are_recorded_and_a_resume_with_other_overrides_is_refused(tmp_path) -> None:
    protocol = write_short_protocol(tmp_path / "protocols", episodes=(2, 1, 1))
    device, answers = write_scripted_device(tmp_path)
    data = tmp_path / "participants"
    base = ["run", "--participant", "P03", "--task", "1", "--device", device, "--answers", str(answers),
            "--data", str(data), "--protocol", str(protocol)]  # fmt: skip
    sets = ["--set", "tasks.task1.reference_force_n=50", "--set", "study.blocks.0.max_episodes=1"]
    res = runner.invoke(app, [*base, *sets])
    assert res.exit_code == 0, res.output
    folder = data / "P03"
    manifest = read_manifest(folder)
    source = ProtocolSource.of(
        protocol, ["study.blocks.0.max_episodes=1", "tasks.task1.reference_force_n=50"]
    )
    assert manifest["protocol_overrides"] == [
        "study.blocks.0.max_episodes=1",
        "tasks.task1.reference_force_n=50",
    ]
    assert manifest["protocol_sha256"] == source.sha256() != ProtocolSource.of(protocol).sha256()
    assert manifest["protocol"]["tasks"]["task1"]["reference_force_n"] == 50.0
    human = read_episodes(folder).query("phase == 'human'")
    assert list(human["episode"]) == [1]  # the overridden episode limit, not the file's 2
    before = (folder / "episodes.csv").read_bytes()

    for other in (
        [],
        ["--set", "tasks.task1.reference_force_n=51", "--set", "study.blocks.0.max_episodes=1"],
    ):
        refused = runner.invoke(app, [*base, "--resume", *other])
        assert refused.exit_code == 2
        (line,) = refused.stderr.splitlines()
        assert "differs from the protocol P03 started with" in line
        assert (
            "--set then: --set study.blocks.0.max_episodes=1 --set tasks.task1.reference_force_n=50" in line
        )
    assert (folder / "episodes.csv").read_bytes() == before

    same = runner.invoke(app, [*base, "--resume", *reversed_pairs(sets)])  # the same overrides, other order
    assert same.exit_code == 0, same.output
    assert "everything requested is already recorded" in same.output


def reversed_pairs(sets: list[str]) -> list[str]:
    pairs = [sets[i : i + 2] for i in range(0, len(sets), 2)]
    return [item for pair in reversed(pairs) for item in pair]


def test_a_bad_override_or_seed_is_one_line_before_consent_and_writes_nothing(tmp_path, capsys) -> None:
    protocol = write_short_protocol(tmp_path / "protocols")
    data = tmp_path / "participants"
    base = ["run", "--participant", "P01", "--task", "1", "--data", str(data), "--protocol", str(protocol),
            "--no-display"]  # fmt: skip
    cases = [
        (["--seed", str(2**70)], f"'--seed': Input should be less than or equal to {SESSION_SEED_MAX}"),
        (["--seed", "-1"], "'--seed'"),
        (["--set", "learning.ppo.learning_rat=1e-3"], "did you mean learning.ppo.learning_rate?"),
        (["--set", "tasks.task1.duration_s=abc"], "--set tasks.task1.duration_s=abc: tasks.task1.duration_s"),
        (["--set", "nonsense"], "expected KEY=VALUE"),
    ]
    for extra, needle in cases:
        code = main([*base, *extra])
        err = capsys.readouterr().err
        assert code == 2 and needle in err and len(err.strip().splitlines()) == 1, (extra, err)
        assert "Traceback" not in err
        assert not data.exists()


def test_baseline_and_check_take_the_same_overrides(tmp_path) -> None:
    protocol = write_short_protocol(tmp_path / "protocols")
    shown = runner.invoke(
        app, ["protocol", "check", str(protocol), "--show", "--set", "learning.ppo.n_epochs=2"]
    )
    assert shown.exit_code == 0 and "  n_epochs: 2\n" in shown.stdout
    out = tmp_path / "run"
    args = ["baseline", "--task", "1", "--episodes", "1", "--protocol", str(protocol)]
    res = runner.invoke(
        app, [*args, "--seed", "0", "--out", str(out), "--set", "learning.ppo.n_epochs=2", "--json"]
    )
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["runs"][0]["episodes"] == 1
    refused = runner.invoke(app, [*args, "--out", str(tmp_path / "r2"), "--set", "learning.ppo.n_epochs=0"])
    assert refused.exit_code == 2 and "learning.ppo.n_epochs" in refused.stderr
    assert not (tmp_path / "r2").exists()
