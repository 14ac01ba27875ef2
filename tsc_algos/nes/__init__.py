"""Plan search for fixed-time plans: the paper's NES (its first stage) and CMA-ES."""

from tsc_algos.nes.cmaes import CMAESTrainer
from tsc_algos.nes.evaluators import (
    Evaluator,
    ProcessPoolEvaluator,
    RayEvaluator,
    SequentialEvaluator,
    make_evaluator,
)
from tsc_algos.nes.loss import NESLoss, PlanParameters, centered_ranks
from tsc_algos.nes.perturbation import PerturbationSampler, PlanGeometry, integer_members
from tsc_algos.nes.run import make_trainer
from tsc_algos.nes.trainer import NESConfig, NESTrainer

__all__ = ["CMAESTrainer", "Evaluator", "NESConfig", "NESLoss", "NESTrainer", "PerturbationSampler",
           "PlanGeometry", "PlanParameters", "ProcessPoolEvaluator", "RayEvaluator",
           "SequentialEvaluator", "centered_ranks", "integer_members", "make_evaluator",
           "make_trainer"]
