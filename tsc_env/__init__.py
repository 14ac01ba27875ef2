"""tsc_env: a cycle-based PettingZoo environment for traffic-signal control over SUMO.

Importing the package registers every scenario in PettingZoo's registry. It never imports torch.
"""

from tsc_env.env import CycleSignalEnv, env, parallel_env
from tsc_env.metrics import EpisodeMetrics, episode_metrics
from tsc_env.plan import IntersectionProgram, Phase, PlanError, SignalPlan
from tsc_env.registration import register_all
from tsc_env.scenarios import Scenario, get_scenario, list_scenarios
from tsc_env.simulation import SumoError

__version__ = "0.1.0"

ENV_IDS = register_all()

__all__ = [
    "ENV_IDS",
    "CycleSignalEnv",
    "EpisodeMetrics",
    "IntersectionProgram",
    "Phase",
    "PlanError",
    "Scenario",
    "SignalPlan",
    "SumoError",
    "env",
    "episode_metrics",
    "get_scenario",
    "list_scenarios",
    "parallel_env",
]
