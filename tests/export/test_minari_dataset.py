"""minari_dataset.py: a recorded session as Minari datasets, loaded back with minari.load_dataset, checked
against episodes.csv and the step files; the recovered env steps; bad requests leave nothing behind."""

from __future__ import annotations

import errno
import shutil
from pathlib import Path

import minari
import numpy as np
import pytest

from coadapt_study.errors import CoadaptError, ExportError
from coadapt_study.export.minari_dataset import dataset_id, export_minari, remove_stale_staging
from coadapt_study.recording.readers import read_episodes, read_manifest, read_steps
from coadapt_study.recording.records import vector_columns


def _episode_metadata(dataset):
    return list(dataset.storage.get_episode_metadata(dataset.episode_indices))


def test_a_recorded_session_loads_with_minari_and_matches_the_recorded_files(recorded, minari_root):
    result = export_minari(recorded, minari_root)
    episodes = read_episodes(recorded / "P01")
    manifest = read_manifest(recorded / "P01")
    assert [d.dataset_id for d in result.datasets] == ["coadapt/Task1/human-v0", "coadapt/Task2/human-v0"]
    for exported in result.datasets:
        dataset = minari.load_dataset(exported.dataset_id)
        rows = episodes[(episodes["task"] == exported.task) & (episodes["phase"] == "human")]
        assert dataset.total_episodes == len(rows) == exported.episodes
        assert dataset.total_steps == rows["steps"].sum() == exported.steps
        for ep, meta, row in zip(
            dataset.iterate_episodes(), _episode_metadata(dataset), rows.to_dict("records"), strict=True
        ):
            steps = read_steps(recorded / "P01", row["task"], "human", row["episode"])
            n_act = dataset.action_space.shape[0]
            assert len(ep) == len(steps) == row["steps"]
            assert ep.rewards.sum() == pytest.approx(steps["reward"].sum(), rel=1e-12)
            assert ep.rewards.sum() == pytest.approx(row["return"], rel=1e-9)  # episodes.csv's return
            np.testing.assert_array_equal(
                ep.actions, steps[vector_columns("action_exec", n_act)].to_numpy(np.float32)
            )
            np.testing.assert_array_equal(
                ep.observations[:-1], steps[vector_columns("obs", 33)].to_numpy(np.float32)
            )
            np.testing.assert_array_equal(
                ep.infos["action_ai"][1:], steps[vector_columns("action_ai", n_act)].to_numpy(np.float32)
            )
            np.testing.assert_array_equal(ep.infos["f_human_n"][1:], steps["f_human_n"].to_numpy())
            assert np.isnan(ep.infos["f_human_n"][0])
            assert ep.truncations[-1] and not ep.truncations[:-1].any() and not ep.terminations.any()
            assert meta["participant"] == "P01" and meta["condition"] == manifest["condition"]
            assert (meta["task"], meta["phase"], meta["episode"]) == (exported.task, "human", row["episode"])
            assert meta["diverged"] is False and meta["final_observation_repeated"] is True
        assert dataset.observation_space.shape == (33,) and dataset.action_space.shape == (2,)
    assert result.bytes_on_disk == sum(p.stat().st_size for p in minari_root.rglob("*") if p.is_file())


def test_the_recovered_env_is_the_recorded_protocols_and_steps(recorded, minari_root):
    export_minari(recorded, minari_root, phases=["human", "test"])
    dataset = minari.load_dataset("coadapt/Task2/human-test-v0")
    assert dataset.total_episodes == 3  # 2 human episodes and the block's test
    env = dataset.recover_environment()
    try:
        assert env.observation_space == dataset.observation_space and env.action_space == dataset.action_space
        base = env.unwrapped
        assert base.task == 2 and base.episode_steps == 50  # the recorded 1 s episodes, not the shipped 6 s
        obs, _ = env.reset(seed=0)
        assert dataset.observation_space.contains(obs)
        ep = next(dataset.iterate_episodes())
        total, n = 0.0, 0
        for action in ep.actions:
            obs, reward, terminated, truncated, info = env.step(action)
            total, n = total + reward, n + 1
            if terminated or truncated:
                break
        assert n == len(ep) and truncated and np.isfinite(total)
        assert "f_human_n" in info
    finally:
        env.close()


def test_episodes_shorter_than_the_task_are_terminations(tmp_path, minari_root):
    from coadapt_study.testing.fake_cohort import generate_cohort

    cohort = generate_cohort(
        tmp_path / "cohort", participants=2, tasks=1, episodes=2, steps=20, retrain=False
    )
    result = export_minari(cohort.data, minari_root, participants=["P02"])
    dataset = minari.load_dataset(result.datasets[0].dataset_id)
    assert dataset.total_episodes == 2 and dataset.total_steps == 40
    for ep, meta in zip(dataset.iterate_episodes(), _episode_metadata(dataset), strict=True):
        assert ep.terminations[-1] and not ep.truncations.any()  # 20 ticks of a 200-tick task: diverged
        assert meta["participant"] == "P02" and meta["diverged"] is True


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"participants": ["P07"]}, "participant P07: not recorded in"),
        ({"phases": ["probe"]}, "phase probe: no recorded episodes for P01"),
        ({"phases": ["autonomous"]}, "phase autonomous: no recorded episodes for P01"),
    ],
)
def test_a_request_the_data_cannot_meet_is_one_line_and_writes_nothing(recorded, tmp_path, kwargs, needle):
    out = tmp_path / "datasets"
    with pytest.raises(ExportError, match=needle) as info:
        export_minari(recorded, out, **kwargs)
    assert "\n" not in str(info.value)
    assert list(tmp_path.iterdir()) == []


def test_an_empty_data_folder_is_refused(tmp_path):
    (tmp_path / "empty").mkdir()
    with pytest.raises(ExportError, match=r"--data .*empty: no recorded participants"):
        export_minari(tmp_path / "empty", tmp_path / "datasets")
    assert not (tmp_path / "datasets").exists()


def test_an_out_holding_a_dataset_is_refused_and_kept(recorded, minari_root):
    export_minari(recorded, minari_root)
    before = sorted(p.relative_to(minari_root) for p in minari_root.rglob("*"))
    with pytest.raises(ExportError, match=r"--out .*: holds a Minari dataset \(coadapt/Task1/human-v0\)"):
        export_minari(recorded, minari_root)
    assert sorted(p.relative_to(minari_root) for p in minari_root.rglob("*")) == before


def test_an_empty_out_folder_is_used(recorded, minari_root):
    minari_root.mkdir()
    assert export_minari(recorded, minari_root).episodes == 5


def test_a_broken_steps_file_mid_export_leaves_nothing_behind(recorded, tmp_path):
    data = tmp_path / "participants"
    shutil.copytree(recorded, data)
    (data / "P01" / "steps" / "task2_human_ep002.parquet").write_bytes(b"not parquet")
    with pytest.raises(CoadaptError, match=r"task2_human_ep002\.parquet") as info:
        export_minari(data, tmp_path / "datasets")  # Task 1's dataset was written before Task 2 failed
    assert "\n" not in str(info.value)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["participants"]


def test_dataset_ids_name_the_task_and_the_phases():
    assert dataset_id(3, ["human", "test"]) == "coadapt/Task3/human-test-v0"


def test_a_relative_out_is_written_where_it_names(recorded, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "ds"))
    result = export_minari(recorded, Path("ds"))  # the README's form: Minari must not see it relative
    assert result.out == tmp_path / "ds"
    assert minari.load_dataset("coadapt/Task1/human-v0").total_episodes == 3


def test_a_failed_export_removes_the_parent_folders_it_created(recorded, tmp_path, monkeypatch):
    data = tmp_path / "participants"
    shutil.copytree(recorded, data)
    (data / "P01" / "steps" / "task2_human_ep002.parquet").write_bytes(b"not parquet")
    monkeypatch.chdir(tmp_path)
    with pytest.raises(CoadaptError, match=r"task2_human_ep002\.parquet"):
        export_minari(data, Path("./sub/ds"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["participants"]


def test_a_full_disk_mid_export_is_one_line_and_leaves_nothing(recorded, tmp_path, monkeypatch):
    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(minari, "create_dataset_from_buffers", full)
    with pytest.raises(
        ExportError, match=r"^--out .*datasets: cannot write the datasets: No space left on device$"
    ):
        export_minari(recorded, tmp_path / "new" / "datasets")
    assert list(tmp_path.iterdir()) == []


def test_an_out_inside_the_data_folder_is_refused(recorded, tmp_path):
    with pytest.raises(ExportError, match="must not be inside the data folder"):
        export_minari(recorded, recorded / "P01" / "ds")
    assert not (recorded / "P01" / "ds").exists()


def test_a_participant_without_episodes_of_the_phases_is_named_as_skipped(recorded, tmp_path):
    data = tmp_path / "participants"
    shutil.copytree(recorded, data)
    shutil.copytree(data / "P01", data / "P02")
    text = (data / "P02" / "episodes.csv").read_text()
    (data / "P02" / "episodes.csv").write_text(text.splitlines()[0] + "\n")  # header only
    result = export_minari(data, tmp_path / "datasets")
    assert result.skipped == (f"P02: no human episodes in {data / 'P02' / 'episodes.csv'}; not exported",)
    assert result.episodes == 5


def test_the_staging_folders_of_a_killed_export_are_removed(recorded, tmp_path):
    (tmp_path / ".datasets.partial-abc" / "coadapt").mkdir(parents=True)  # what kill -9 left
    (tmp_path / ".other.partial-abc").mkdir()
    assert remove_stale_staging(tmp_path / "datasets") == [tmp_path / ".datasets.partial-abc"]
    assert sorted(p.name for p in tmp_path.iterdir()) == [".other.partial-abc"]
