"""The bounded actor's plan step (``plan_step_s``): a learned state-independent shift of each
green on top of the state-dependent band.

- with zero network output the greens are the base plan shifted by the plan step, zero-sum and
  within ``plan_step_s``; the state-dependent part moves them at most ``delta`` around it;
- the trainer learns the shift at its own rate and the exported policy keeps it
  (tests/test_maddpg.py, beside its small dataset);
- asking for a plan step without the exact projection is refused, naming what is valid.
"""

from __future__ import annotations

import pytest
import torch
from conftest import exact_actors_3x2

from tsc_algos.maddpg import BoundedActors, Normalizer, OfflineConfig

BASE = torch.tensor([[60.0, 40.0, 20.0], [80.0, 30.0, 0.0]])
N_GREENS = [3, 2]


def actors(plan_step_s=10.0, delta=5.0, raw=((0.0, 0.0, 0.0), (0.0, 0.0))):
    return exact_actors_3x2(delta, raw, plan_step_s=plan_step_s)


def test_plan_step_shifts_the_plan_and_the_state_dependent_part_stays_within_delta():
    a = actors()
    with torch.no_grad():
        a.plan_shift.copy_(torch.tensor([[20.0, -20.0, 0.0], [-20.0, 20.0, 0.0]]))
        g = a(torch.zeros(1, 2, 3))[0]
    # tanh(20) = 1: +-10 s, zero-sum already, so the projection keeps it
    torch.testing.assert_close(g[0], torch.tensor([70.0, 30.0, 20.0]))
    torch.testing.assert_close(g[1, :2], torch.tensor([70.0, 40.0]))
    assert g[1, 2] == 0
    # saturated networks on top: at most delta more, still zero-sum, within the green bounds
    sat = actors(raw=((20.0, -20.0, -20.0), (20.0, -20.0)))
    with torch.no_grad():
        sat.plan_shift.copy_(a.plan_shift)
        h = sat(torch.zeros(1, 2, 3))[0]
    for j, n in enumerate(N_GREENS):
        assert h[j, :n].sum() == pytest.approx(float(BASE[j, :n].sum()), abs=1e-4)
        assert (h[j, :n] - g[j, :n]).abs().max() <= 5.0 + 1e-4
        assert (h[j, :n] >= 10.0 - 1e-4).all() and (h[j, :n] <= 90.0 + 1e-4).all()
    torch.testing.assert_close(h[0], torch.tensor([75.0, 27.5, 17.5]))
    # off: no parameter, the actor is the plain exact one
    assert not hasattr(actors(plan_step_s=0.0), "plan_shift")


def test_plan_step_needs_the_exact_projection():
    norm = Normalizer(torch.zeros(2, 3), torch.ones(2, 3))
    with pytest.raises(ValueError, match=r"plan_step_s=5\.0 needs projection='exact'"):
        BoundedActors([3, 3], N_GREENS, norm, BASE, 5.0, plan_step_s=5.0)
    with pytest.raises(ValueError, match=r"plan_step_s=-1\.0; expected seconds >= 0"):
        BoundedActors([3, 3], N_GREENS, norm, BASE, 5.0, projection="exact", plan_step_s=-1.0)
    with pytest.raises(ValueError, match="bounded_projection='exact'"):
        OfflineConfig(plan_step_s=5.0)
