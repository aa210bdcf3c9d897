"""EpisodeTrainer's model file (ppo/training.py): a zip that cannot be written is named in one line."""

from __future__ import annotations

import pytest

from coadapt_study.errors import RecordingError
from coadapt_study.ppo.training import EpisodeTrainer
from coadapt_study.protocol.loader import shipped_protocol


def test_a_model_that_cannot_be_written_is_refused_naming_its_file(tmp_path) -> None:
    trainer = EpisodeTrainer(shipped_protocol(), 1, seed=0)
    (tmp_path / "a-file").write_text("not a folder")
    target = tmp_path / "a-file" / "model.zip"  # the writer's OSError names no file
    with pytest.raises(RecordingError) as caught:
        trainer.save(target)
    message = str(caught.value)
    assert str(target) in message and "\n" not in message
    assert not target.exists()
