"""The whole two-stage pipeline end to end on a tiny user model (minutes become seconds)."""

from __future__ import annotations

import json

from tsc_algos.cli import main


def test_pipeline_end_to_end(user_model, tmp_path, capsys):
    out = tmp_path / "pipe"
    assert main(["pipeline", "--scenario", str(user_model), "--budget", "20", "--iterations", "4",
                 "--eval-every", "2", "--workers", "2", "--out", str(out)]) == 0
    report = (out / "report.md").read_text()
    for name in ("current", "NES plan", "offline MADDPG", "webster", "actuated"):
        assert f"| {name} |" in report
    assert len(list((out / "nes" / "dataset" / "chunks").iterdir())) == 20
    curve = json.loads((out / "marl" / "curve.json").read_text())
    assert [r["iteration"] for r in curve] == [2, 4]
    assert all(r["waiting_time_s"] > 0 for r in curve)  # evaluated in separate processes
    assert "Pipeline report" in capsys.readouterr().out
