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
from tsc_algos.maddpg.policy import DeployedPolicy, export_policy, load_policy, mean_plan
from tsc_algos.maddpg.trainer import (
    COMPONENTS,
    OFFLINE_PRESETS,
    OfflineConfig,
    OfflineTrainer,
    process_evaluator,
)

__all__ = ["COMPONENTS", "OFFLINE_PRESETS", "Actors", "BoundedActors", "CentralCritics",
           "DeployedPolicy", "Normalizer", "OfflineConfig", "OfflineMADDPGLoss", "OfflineTrainer",
           "TruncatedValueLoss", "TruncatedValueNet", "UnboundedActors", "export_policy",
           "load_policy", "mean_plan", "process_evaluator"]
