"""``benchmarks/average_checkpoints.py``: the uniform weight average of one run's exported
checkpoints is an exported policy whose network weights are the mean of theirs; one checkpoint
averaged is that checkpoint's controller; checkpoints of different runs are refused."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest
import torch
from conftest import exported_untrained_policies

from tsc_algos.data.spec import DatasetSpec
from tsc_algos.maddpg.policy import export_policy, load_policy

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "average_checkpoints.py"
_spec = importlib.util.spec_from_file_location("average_checkpoints", SCRIPT)
average = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(average)


@pytest.fixture
def checkpoints(short_arterial5, tmp_path):
    """Two exported policies of the same layout with different weights, the env's base plan
    and an observation of each agent."""
    return exported_untrained_policies(short_arterial5, tmp_path, (1, 2))


def test_the_average_holds_the_mean_weights(checkpoints, tmp_path):
    paths, plan, _ = checkpoints
    out = average.average_checkpoints(paths, plan, tmp_path / "avg.pt")
    a, b, m = (torch.load(p, weights_only=True)["state_dict"] for p in (*paths, out))
    weights = [k for k in m if k.startswith("nets.")]
    assert weights and all(not torch.equal(a[k], b[k]) for k in weights if k.endswith("weight"))
    for k in weights:
        torch.testing.assert_close(m[k], (a[k] + b[k]) / 2)
    assert load_policy(out).base_plan.greens == plan.greens


def test_one_checkpoint_averaged_is_that_controller(checkpoints, tmp_path):
    paths, plan, obs = checkpoints
    out = average.average_checkpoints(paths[:1], plan, tmp_path / "one.pt")
    same, orig, other = (load_policy(p)(obs) for p in (out, *paths))
    assert all(np.array_equal(same[a], orig[a]) for a in orig)
    assert any(not np.array_equal(other[a], orig[a]) for a in orig)  # the check can fail


def test_checkpoints_of_another_run_and_no_checkpoint_are_refused(checkpoints, tmp_path):
    paths, plan, _ = checkpoints
    spec = torch.load(paths[0], weights_only=True)["spec"] | {"scenario": "elsewhere"}
    foreign = export_policy(load_policy(paths[0]).actors, plan, DatasetSpec.from_dict(spec),
                            tmp_path / "foreign.pt")
    with pytest.raises(ValueError, match=r"foreign\.pt is not a checkpoint of the same run"):
        average.average_checkpoints([*paths, foreign], plan, tmp_path / "x.pt")
    with pytest.raises(ValueError, match="no checkpoints to average"):
        average.average_checkpoints([], plan, tmp_path / "x.pt")
    assert not (tmp_path / "x.pt").exists()
