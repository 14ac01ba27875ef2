"""Offline MADDPG with bounded action, batch augmentation, SRC and truncated values."""

from tsc_algos.maddpg.loss import OfflineMADDPGLoss, TruncatedValueLoss
from tsc_algos.maddpg.modules import (
    Actors,
    BoundedActors,
    CentralCritics,
    Normalizer,
    TruncatedValueNet,
    UnboundedActors,
)
from tsc_algos.maddpg.policy import (
    DeployedPolicy,
    EnsemblePolicy,
    export_ensemble,
    export_policy,
    load_policy,
    mean_plan,
)
from tsc_algos.maddpg.trainer import COMPONENTS, OfflineConfig, OfflineTrainer, process_evaluator

__all__ = ["COMPONENTS", "Actors", "BoundedActors", "CentralCritics", "DeployedPolicy",
           "EnsemblePolicy", "Normalizer", "OfflineConfig", "OfflineMADDPGLoss", "OfflineTrainer",
           "TruncatedValueLoss", "TruncatedValueNet", "UnboundedActors", "export_ensemble",
           "export_policy", "load_policy", "mean_plan", "process_evaluator"]
