"""The NES update as a TorchRL loss, and centered-rank fitness shaping.

With perturbations applied as ``delta_i = sigma * eps_i`` (seconds) and shaped fitness ``F_i``, the
paper's update (eq. ES_update) is

    theta <- theta + alpha / (n sigma) * sum_i F_i eps_i.

:class:`NESLoss` returns ``loss_nes = -(1 / (n sigma)) * sum_i F_i <eps_i, theta>`` whose gradient
with respect to theta is minus that estimate, so ``torch.optim.SGD(lr=alpha)`` performs exactly the
paper's step and any other torch optimizer (Adam, ...) can be used instead.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torch import nn
from torchrl.objectives import LossModule


def centered_ranks(fitness: torch.Tensor) -> torch.Tensor:
    """Rank transformation to [-0.5, 0.5] (best = +0.5), mean zero; ties share their mean rank."""
    f = torch.as_tensor(fitness, dtype=torch.float64).reshape(-1)
    n = f.numel()
    if n == 1:
        return torch.zeros(1, dtype=torch.float64)
    order = torch.argsort(f, stable=True)
    ranks = torch.empty(n, dtype=torch.float64)
    ranks[order] = torch.arange(n, dtype=torch.float64)
    for value in torch.unique(f):  # average the ranks of ties
        tie = f == value
        if tie.sum() > 1:
            ranks[tie] = ranks[tie].mean()
    return ranks / (n - 1) - 0.5


class PlanParameters(TensorDictModuleBase):
    """theta, the plan's greens (seconds), as a torch parameter; writes it to ``"theta"``."""

    in_keys: list = []
    out_keys = ["theta"]

    def __init__(self, theta: torch.Tensor):
        super().__init__()
        self.theta = nn.Parameter(torch.as_tensor(theta, dtype=torch.float64).clone())

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        tensordict.set("theta", self.theta.expand(*tensordict.batch_size, -1))
        return tensordict


class NESLoss(LossModule):
    """Natural-evolution-strategies loss over a generation.

    Input TensorDict, batch ``[n]`` (one row per member): ``"perturbation"`` [n, D] the applied
    perturbations ``delta_i`` in seconds and ``"shaped_fitness"`` [n] (e.g. centered ranks; higher
    is better). Output: ``loss_nes`` (its gradient w.r.t. theta is minus the NES estimate) and
    ``grad_norm_estimate`` for logging.
    """

    @dataclass
    class _AcceptedKeys:
        """Configurable input keys (``loss.set_keys(perturbation=...)``)."""

        perturbation: str = "perturbation"
        shaped_fitness: str = "shaped_fitness"

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys

    def __init__(self, plan_module: PlanParameters, sigma: float):
        super().__init__()
        if not sigma > 0:
            raise ValueError(f"sigma={sigma!r}; expected > 0 seconds")
        self.plan_module = plan_module
        self.register_buffer("sigma", torch.tensor(float(sigma), dtype=torch.float64))

    def _forward_value_estimator_keys(self, **kwargs) -> None:
        pass

    @property
    def theta(self) -> nn.Parameter:
        return self.plan_module.theta

    def estimate(self, tensordict: TensorDictBase) -> torch.Tensor:
        """The NES gradient estimate (1 / (n sigma)) sum_i F_i eps_i (no autograd)."""
        delta = tensordict.get(self.tensor_keys.perturbation).to(torch.float64)
        fit = tensordict.get(self.tensor_keys.shaped_fitness).to(torch.float64).reshape(-1)
        eps = delta / self.sigma
        return (fit[:, None] * eps).sum(0) / (fit.numel() * self.sigma)

    def forward(self, tensordict: TensorDictBase) -> TensorDict:
        est = self.estimate(tensordict).detach()
        loss = -(est * self.theta).sum()
        return TensorDict({"loss_nes": loss, "grad_norm_estimate": est.norm()}, batch_size=[])
