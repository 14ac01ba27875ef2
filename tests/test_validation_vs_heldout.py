"""``benchmarks/validation_vs_heldout.py``: policies are matched across the two seed sets by
their path (ablation runs' ``evals.json`` for validation, ``tsc bench`` results for either),
only with all three seeds of both, and the correlation is the one of their means."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"
sys.path.insert(0, str(BENCH))  # the script imports the benchmarks' ``common``
_spec = importlib.util.spec_from_file_location("validation_vs_heldout",
                                               BENCH / "validation_vs_heldout.py")
vvh = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(vvh)


def _bench(path: Path, rows: dict[str, dict[int, float]]) -> None:
    eps = {f"arterial5|{c}|{s}": {"scenario": "arterial5", "controller": c, "seed": s,
                                  "waiting_time_s": w}
           for c, per in rows.items() for s, w in per.items()}
    # the same controller on another map: not mixed in
    eps |= {f"grid4x4|{c}|{s}": {"scenario": "grid4x4", "controller": c, "seed": s,
                                "waiting_time_s": 99.0}
            for c, per in rows.items() for s in per}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"episodes": eps}))


def test_policies_are_matched_by_path_and_need_every_seed(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    run = Path("runs/abl/v/seed0")
    run.mkdir(parents=True)
    # checkpoints 1000-4000 of one run; 4000 is evaluated on two validation seeds only
    (run / "evals.json").write_text(json.dumps({
        "1000|20000,20001,20002": 46.0, "2000|20000,20001,20002": 45.0,
        "3000|20000,20001,20002": 44.0, "4000|20000,20001": 40.0}))
    held = {f"policy:{run}/policy-{i:06d}.pt": {10000: h - 1, 10001: h, 10002: h + 1}
            for i, h in ((1000, 47.0), (2000, 45.0), (3000, 46.0), (4000, 44.0))}
    held["policy:runs/other.pt"] = {10000: 50.0, 10001: 50.0}  # a seed missing: left out
    held["policy:runs/swa.pt"] = {10000: 43.0, 10001: 44.0, 10002: 45.0}
    _bench(Path("runs/b-held/results.json"), held)
    _bench(Path("runs/b-val/results.json"),
           {"policy:runs/swa.pt": {20000: 42.0, 20001: 43.0, 20002: 44.0}})
    out = tmp_path / "out.json"
    assert vvh.main(["--runs", "runs/**/evals.json", "--heldout", "runs/b-held/results.json",
                     "--validation", "runs/b-val/results.json", "--below", "45.5",
                     "--json", str(out)]) == 0
    res = json.loads(out.read_text())
    got = {p["policy"]: (p["validation_waiting_s"], p["heldout_waiting_s"])
           for p in res["policies"]}
    assert got == {f"policy:{run}/policy-001000.pt": (46.0, 47.0),
                   f"policy:{run}/policy-002000.pt": (45.0, 45.0),
                   f"policy:{run}/policy-003000.pt": (44.0, 46.0),
                   "policy:runs/swa.pt": (43.0, 44.0)}
    v, h = np.array([43.0, 44.0, 45.0, 46.0]), np.array([44.0, 46.0, 45.0, 47.0])
    assert res["correlation"]["all"]["pearson"] == pytest.approx(np.corrcoef(v, h)[0, 1])
    assert res["correlation"]["all"]["spearman"] == pytest.approx(0.8)
    below = res["correlation"]["validation_below_45.5"]
    assert below["policies"] == 3 and below["heldout_mean"] == pytest.approx(45.0)
    assert below["spearman"] == pytest.approx(0.5)


def test_too_few_policies_is_an_error(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _bench(Path("h.json"), {"policy:a.pt": {s: 1.0 for s in (10000, 10001, 10002, 20000, 20001,
                                                             20002)}})
    with pytest.raises(SystemExit, match="1 policies have both seed sets"):
        vvh.main(["--runs", "none/*.json", "--heldout", "h.json", "--validation", "h.json",
                  "--json", str(tmp_path / "o.json")])
