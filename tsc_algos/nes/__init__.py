"""NES for fixed-time plans (the paper's first stage)."""

from tsc_algos.nes.evaluators import (
    Evaluator,
    ProcessPoolEvaluator,
    RayEvaluator,
    SequentialEvaluator,
    make_evaluator,
)
from tsc_algos.nes.loss import NESLoss, PlanParameters, centered_ranks
from tsc_algos.nes.perturbation import PerturbationSampler, PlanGeometry, integer_members
from tsc_algos.nes.trainer import NESConfig, NESTrainer

__all__ = ["Evaluator", "NESConfig", "NESLoss", "NESTrainer", "PerturbationSampler",
           "PlanGeometry", "PlanParameters", "ProcessPoolEvaluator", "RayEvaluator",
           "SequentialEvaluator", "centered_ranks", "integer_members", "make_evaluator"]
