"""The ``tsc`` command on the base install: scenarios and evaluate."""

from __future__ import annotations

import json

from tsc_algos.cli import main
from tsc_env.scenarios import get_scenario


def test_scenarios_lists_arterial5(capsys):
    assert main(["scenarios", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert {"name": "arterial5", "env_id": "tsc/Arterial5-v0"}.items() <= rows[0].items()


def test_evaluate_current_and_saved_plan_agree(capsys, tmp_path, short_arterial5_cfg):
    """Two seeds in two worker processes; a saved copy of the current plan gives the same table.
    arterial5's files on a 600-s window (a .sumocfg): the same check as the full episode."""
    sc = str(short_arterial5_cfg)
    assert main(["evaluate", "--scenario", sc, "--plan", "current", "--seeds", "0", "1",
                 "--json"]) == 0
    first = json.loads(capsys.readouterr().out)
    path = get_scenario(sc).current_plan().save(tmp_path / "plan.json")
    assert main(["evaluate", "--scenario", sc, "--plan", str(path), "--seeds", "0", "1", "--json",
                 "--workers", "1"]) == 0
    second = json.loads(capsys.readouterr().out)
    assert [r["seed"] for r in first["runs"]] == [0, 1]
    assert first["runs"] == second["runs"]
    assert first["runs"][0] != first["runs"][1]
    w = [r["waiting_time_s"] for r in first["runs"]]
    assert abs(first["summary"]["waiting_time_s"]["mean"] - sum(w) / 2) < 1e-9


def test_evaluate_bad_plan_file_is_a_clear_error(capsys, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "tsc-plan/1", "intersections": "oops"}')
    assert main(["evaluate", "--plan", str(bad), "--seeds", "0"]) == 2
    assert "intersections" in capsys.readouterr().err


def test_bench_help_names_every_controller_and_every_option_its_default():
    """The controllers ``tsc bench --help`` lists are the registry's (a new built-in cannot be
    left out), and its options with a default say it."""
    from tsc_algos.cli import build_parser
    from tsc_env.controllers.registry import _usages

    bench = next(a for a in build_parser([])._actions if a.dest == "command").choices["bench"]
    by_dest = {a.dest: a for a in bench._actions}
    listed = by_dest["controllers"].help
    for usage in _usages():
        assert usage.split("[")[0] in listed, usage
    assert "(default: %(default)s)" in by_dest["out"].help
    assert "10000" in bench.format_help()  # the held-out seeds, those the docs report on
