"""The controller registry: a spec string (``name`` or ``prefix:arg``) -> a :class:`Controller`.

A *controller* says how to run one kind of control in an episode: the env arguments it needs,
its base plan, and how to build its policy from the env (or, for control that SUMO runs itself,
how to run an episode outside the env). ``tsc bench``, evaluation and data collection resolve
every controller here, the way Gymnasium and PettingZoo resolve ``entry_point="module:attr"``:

1. names registered in this process (:func:`register_controller`; the baselines register
   themselves when :mod:`tsc_env.controllers` is imported);
2. Python entry points of the group ``tsc.controllers`` (an installed package adds its own
   controllers this way; ``tsc_algos`` registers ``policy`` and ``policy-nofallback`` so that
   ``tsc_env`` never imports it), loaded on first use;
3. otherwise a spec ``module:callable`` is a third-party agent: ``callable(env) -> policy``.

A registered *factory* is ``factory(arg) -> Controller``: ``arg`` is the text after the first
``:`` (``None`` for a plain name); its optional attribute ``usage`` (e.g. ``"plan:PATH"``) is
how error messages show it. Registrations made in this process travel to the worker
processes of :mod:`tsc_env.rollout` (the factory must be importable by its qualified name).
"""

from __future__ import annotations

import contextlib
import importlib
import os
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib.metadata import entry_points
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from tsc_env.plan import SignalPlan
    from tsc_env.scenarios import Scenario

ENTRY_POINT_GROUP = "tsc.controllers"
"""The entry-point group that packages use to add controllers."""


class ControllerError(RuntimeError):
    """A controller that cannot be resolved or built, or a third-party policy that failed."""


@dataclass(frozen=True)
class Controller:
    """How an episode of one controller runs."""

    name: str
    """The spec it was resolved from (the bench's row label)."""
    make_policy: Callable | None = None
    """``make_policy(env) -> policy``; without it the controller is its (fixed-time) plan."""
    env_kwargs: Mapping = field(default_factory=dict)
    """Arguments of :class:`~tsc_env.env.CycleSignalEnv` it needs (e.g. its observation)."""
    plan: Callable | None = None
    """``plan(scenario) -> SignalPlan``: the env's base plan (and, without ``make_policy``, the
    fixed-time plan itself)."""
    outside_env: Callable | None = None
    """For control SUMO runs itself: ``outside_env(scenario, seed) -> EpisodeMetrics``."""


ControllerFactory = Callable[[str | None], Controller]

_registered: dict[str, ControllerFactory] = {}
_builtin: set[str] = set()


def register_controller(name: str, factory: ControllerFactory, *, builtin: bool = False) -> None:
    """Make ``name`` (and ``name:ARG``) resolve to ``factory(ARG)``.

    ``builtin`` marks the package's own baselines (they register at import in every process);
    other registrations are sent to worker processes by :func:`registrations`.
    """
    if not isinstance(name, str) or not name or ":" in name:
        raise ValueError(f"controller name {name!r}: expected a non-empty string without ':'")
    if not callable(factory):
        raise ValueError(f"controller {name!r}: factory {factory!r} is not callable")
    _registered[name] = factory
    if builtin:
        _builtin.add(name)


def registrations() -> dict[str, ControllerFactory]:
    """This process's own (non-built-in) registrations, for worker processes to install."""
    return {k: v for k, v in _registered.items() if k not in _builtin}


def install_registrations(regs: Mapping[str, ControllerFactory]) -> None:
    """Register what :func:`registrations` returned in another process."""
    for name, factory in regs.items():
        register_controller(name, factory)


def _entry_points() -> dict:
    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}


def available_controllers() -> list[str]:
    """Every resolvable name: registered ones and installed entry points (not loaded)."""
    return sorted(set(_registered) | set(_entry_points()))


def _factory(name: str) -> ControllerFactory | None:
    if name in _registered:
        return _registered[name]
    ep = _entry_points().get(name)
    if ep is None:
        return None
    try:
        factory = ep.load()
    except Exception as err:  # an installed plug-in that does not import
        raise ControllerError(f"controller {name!r}: entry point {ep.value!r} of group "
                              f"{ENTRY_POINT_GROUP!r} failed to load ({type(err).__name__}: "
                              f"{err})") from None
    _registered[name] = factory
    _builtin.add(name)  # every process finds it the same way
    return factory


def get_controller(spec: str) -> Controller:
    """The controller of a spec: ``name``, ``prefix:arg`` or ``module:callable``."""
    if not isinstance(spec, str) or not spec:
        raise ValueError(f"controller spec {spec!r}: expected a non-empty string")
    name, sep, arg = spec.partition(":")
    factory = _factory(name)
    if factory is not None:
        return factory(arg if sep else None)
    if sep:
        return third_party_controller(spec)
    raise ValueError(f"unknown controller {spec!r}; valid: {', '.join(_usages())} or "
                     "module:callable (callable(env) -> policy)")


def _usages() -> list[str]:
    """How each resolvable controller is written (a factory's ``usage``, e.g. ``plan:PATH``)."""
    out = []
    for name in available_controllers():
        try:
            factory = _factory(name)
        except ControllerError:
            factory = None
        out.append(getattr(factory, "usage", name))
    return out


class _GuardedPolicy:
    """A third-party policy whose failures name the controller spec in one line."""

    def __init__(self, spec: str, policy: Callable):
        self.spec, self.policy = spec, policy

    def reset(self) -> None:
        if hasattr(self.policy, "reset"):
            with _guard(self.spec, "reset()"):
                self.policy.reset()

    def __call__(self, observations):
        with _guard(self.spec, "policy(observations)"):
            return self.policy(observations)


@contextlib.contextmanager
def _guard(spec: str, what: str):
    """Turn any exception of third-party code into a one-line :class:`ControllerError`."""
    try:
        yield
    except Exception as exc:
        raise ControllerError(f"controller {spec!r}: {what} raised {type(exc).__name__}: "
                              f"{exc}") from None


def third_party_controller(spec: str) -> Controller:
    """``module:callable`` -> a controller whose policy is ``callable(env)`` (modules of the
    working directory are importable, like ``python -m``)."""
    module, _, attr = spec.partition(":")
    if os.getcwd() not in sys.path:
        sys.path.append(os.getcwd())
    try:
        factory = getattr(importlib.import_module(module), attr)
    except Exception as err:  # ImportError, AttributeError, or the module's own failure
        raise ValueError(f"controller {spec!r}: cannot load {attr!r} from module {module!r} "
                         f"({type(err).__name__}: {err})") from None
    if not callable(factory):
        raise ValueError(f"controller {spec!r}: {attr!r} is not callable")

    def make_policy(env, _spec=spec, _factory=factory):
        with _guard(_spec, "building the policy (callable(env))"):
            policy = _factory(env)
        if not callable(policy):
            raise ControllerError(f"controller {_spec!r}: callable(env) returned "
                                  f"{type(policy).__name__}, not a policy (a callable)")
        return _GuardedPolicy(_spec, policy)

    return Controller(spec, make_policy=make_policy)


def fixed_time_plan(spec: str, scenario: Scenario, name: str = "plan") -> SignalPlan:
    """The fixed-time plan ``spec`` names on ``scenario``: ``'current'``, a plan JSON file, or
    a fixed-time controller's plan (``webster``, ``webster:greenwave``,
    ``cycle-adaptation[:unified|:coordinated]``, ``plan:PATH``; Webster's is calibrated on one
    run of the current plan, SUMO seed 0; SUMO's tools route the demand with seed 0). What a
    plan search starts from (``tsc search --plan``, ``tsc pipeline --start``): a start other
    than today's plan helps where today's is a uniform template or far from the demand (grid4x4,
    arterial5: docs/benchmarks.md). ``name``: the parameter an unknown ``spec`` is reported
    as (``--plan``, ``start``)."""
    if spec == "current":
        return scenario.current_plan()
    if spec.endswith(".json") or Path(spec).is_file():
        from tsc_env.plan import SignalPlan

        return SignalPlan.load(spec)
    try:
        ctrl = get_controller(spec)
    except ValueError:
        ctrl = None
    if ctrl is None or ctrl.plan is None or ctrl.make_policy is not None:
        raise ValueError(f"{name} {spec!r}: expected 'current', a plan JSON file or a fixed-time "
                         "controller (webster, webster:greenwave, cycle-adaptation"
                         "[:unified|:coordinated], plan:PATH)")
    return ctrl.plan(scenario)
