"""The outcomes split by transport on a mixed folder of local and web participants."""

from __future__ import annotations

import json

import pandas as pd

from coadapt_study.analysis.api import analyze
from coadapt_study.analysis.transport import TRANSPORT_FILE
from coadapt_study.learning.success import ENDPOINT_SLUGS, ENDPOINTS
from coadapt_study.recording.records import MANIFEST_FILE


def _set_transport(folder, transport: str | None) -> None:
    path = folder / MANIFEST_FILE
    manifest = json.loads(path.read_text(encoding="utf-8"))
    manifest.pop("transport", None)
    if transport is not None:
        manifest["transport"] = transport
    path.write_text(json.dumps(manifest), encoding="utf-8")


def test_analyze_splits_outcomes_by_transport_on_a_mixed_folder(fresh_cohort, tmp_path):
    folders = sorted(p for p in fresh_cohort.data.iterdir() if (p / MANIFEST_FILE).exists())
    assert len(folders) == 2
    local, web = folders
    _set_transport(local, None)  # a manifest written before transport was recorded counts as local
    _set_transport(web, "web")

    result = analyze(fresh_cohort.data, fresh_cohort.baseline, tmp_path / "out")

    table = pd.read_csv(tmp_path / "out" / TRANSPORT_FILE)
    assert result.tables["transport"] == tmp_path / "out" / TRANSPORT_FILE
    assert sorted(set(table["transport"])) == ["local", "web"]
    outcomes = result.outcomes
    for row in table.itertuples(index=False):
        pid = local.name if row.transport == "local" else web.name
        mine = outcomes.loc[(outcomes["participant"] == pid) & (outcomes["task"] == row.task)]
        assert row.participants == len(mine) == 1
        assert row.tested == int(mine["tested"].sum())
        assert row.successful == int((mine["success"] == True).sum())  # noqa: E712
        for endpoint in ENDPOINTS:
            ets = pd.to_numeric(mine[endpoint], errors="coerce").dropna()
            assert getattr(row, f"reached_{ENDPOINT_SLUGS[endpoint]}") == len(ets)
            if len(ets):
                assert getattr(row, f"{endpoint}_median") == float(ets.iloc[0])
    assert set(table["task"]) == set(result.tasks)
    report = result.report.read_text(encoding="utf-8")
    assert "## By transport" in report and "1 local, 1 web" in report
    package = json.loads((tmp_path / "out" / "datapackage.json").read_text(encoding="utf-8"))
    assert any(r["path"].endswith(TRANSPORT_FILE) for r in package["resources"])
