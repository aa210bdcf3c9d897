"""Per-update diagnostics: the row an arm run appends per update, and what goes to SB3's logger."""

from __future__ import annotations

import math

import pandas as pd
from stable_baselines3.common.logger import Logger

from coadapt_study.ppo.diagnostics import append_diagnostics_row, log_diagnostics
from coadapt_study.recording.update_records import (
    UPDATE_DIAGNOSTICS_COLUMNS,
    UPDATE_DIAGNOSTICS_FILE,
    UpdateDiagnostics,
)


def _diag(update: int, human_ticks: int, r0_q50: float) -> UpdateDiagnostics:
    nan = math.nan
    return UpdateDiagnostics(update, human_ticks, *([0.1] * 10), r0_q50=r0_q50, approx_kl_first_step=nan)


def test_each_update_appends_one_row_with_every_field_in_order(tmp_path):
    append_diagnostics_row(tmp_path, _diag(1, 200, 0.6))
    first = pd.read_csv(tmp_path / UPDATE_DIAGNOSTICS_FILE)
    assert tuple(first.columns) == UPDATE_DIAGNOSTICS_COLUMNS and len(first) == 1  # on disk after one
    append_diagnostics_row(tmp_path, _diag(2, 0, math.nan))
    rows = pd.read_csv(tmp_path / UPDATE_DIAGNOSTICS_FILE)
    assert list(rows["update"]) == [1, 2] and list(rows["human_ticks"]) == [200, 0]
    assert rows["r0_q50"][0] == 0.6 and math.isnan(rows["r0_q50"][1])
    assert {"zero_gradient_share_human", "clip_fraction_first_step", "human_share"} <= set(rows.columns)


def test_every_field_is_logged_under_coadaptive_and_the_count_is_kept_out_of_tensorboard():
    logger = Logger(folder=None, output_formats=[])
    log_diagnostics(logger, _diag(3, 10, 0.5))
    assert logger.name_to_value["coadaptive/r0_q50"] == 0.5
    assert {f"coadaptive/{c}" for c in UPDATE_DIAGNOSTICS_COLUMNS} == set(logger.name_to_value)
    assert logger.name_to_excluded["coadaptive/update"] == ("tensorboard",)
