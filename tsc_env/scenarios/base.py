"""What a scenario is: a SUMO net, its demand, a time window, and the bounds of its plans.

Bundled scenarios ship as plain SUMO sources (nodes, edges, connections, programs, demand) and are
built with netconvert on first use into a cache directory (``$TSC_CACHE_DIR``, default
``~/.cache/tsc``), keyed by a hash of the sources, the netconvert options and the SUMO version, so
the build is deterministic and happens once. Builds are atomic: concurrent workers never see a
half-written net.
"""

from __future__ import annotations

import functools
import hashlib
import os
import subprocess
import tempfile
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from tsc_env.network import DEFAULT_MAX_GREEN_S, DEFAULT_MIN_GREEN_S, BoundSpec, read_plan
from tsc_env.plan import SignalPlan
from tsc_env.simulation import sumo_binary


def cache_dir() -> Path:
    """Where built nets live (``$TSC_CACHE_DIR`` or ``~/.cache/tsc``)."""
    return Path(os.environ.get("TSC_CACHE_DIR", Path.home() / ".cache" / "tsc"))


@dataclass(frozen=True)
class ScenarioFiles:
    """The SUMO inputs of a scenario, ready to run."""

    net_file: str
    route_files: tuple[str, ...]
    additional_files: tuple[str, ...] = ()


@dataclass(frozen=True)
class Scenario:
    """A traffic scenario: files, time window and plan bounds.

    Attributes:
        name: short name used on the command line (``arterial5``).
        env_id: PettingZoo registry id (``tsc/Arterial5-v0``).
        begin_s / end_s: the episode window, simulation seconds; decisions start at ``begin_s``.
        warmup_s: seconds simulated under the base plan before ``begin_s`` (the run starts at
            ``begin_s - warmup_s``); vehicles departing then are excluded from the metrics.
        min_green_s / max_green_s: plan bounds (see :func:`tsc_env.network.read_programs`).
        tls_ids: the controlled intersections (default: every light with a program).
        green_phases: per-light override of which phases are controllable greens.
    """

    name: str
    env_id: str
    description: str
    begin_s: int
    end_s: int
    warmup_s: int = 0
    min_green_s: BoundSpec = DEFAULT_MIN_GREEN_S
    max_green_s: BoundSpec = DEFAULT_MAX_GREEN_S
    tls_ids: tuple[str, ...] | None = None
    green_phases: Mapping[str, Sequence[int]] | None = None
    time_to_teleport_s: int = 300
    sumo_args: tuple[str, ...] = ()
    _files: ScenarioFiles | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not self.end_s > self.begin_s:
            raise ValueError(f"scenario {self.name!r}: end_s={self.end_s} must exceed "
                             f"begin_s={self.begin_s}")
        if self.warmup_s < 0 or self.warmup_s > self.begin_s:
            raise ValueError(f"scenario {self.name!r}: warmup_s={self.warmup_s} must be in "
                             f"[0, begin_s={self.begin_s}]")

    @property
    def start_s(self) -> int:
        """When the simulation starts: the warm-up's beginning."""
        return self.begin_s - self.warmup_s

    def files(self) -> ScenarioFiles:
        """The runnable SUMO files (built on first use for bundled scenarios)."""
        if self._files is None:
            raise NotImplementedError(f"scenario {self.name!r} has no files")
        return self._files

    def current_plan(self) -> SignalPlan:
        """The plan SUMO runs today: the net's static programs, within this scenario's bounds,
        with the net's own timing as offsets counted from ``begin_s`` (green 1 of j starts at
        ``begin_s + offset_s + k C_j``, as in plain SUMO)."""
        return read_plan(self.files().net_file, tls_ids=self.tls_ids,
                         green_phases=self.green_phases, min_green_s=self.min_green_s,
                         max_green_s=self.max_green_s, align_to_s=self.begin_s)


@dataclass(frozen=True)
class BundledScenario(Scenario):
    """A scenario whose net is built from plain SUMO sources shipped with the package."""

    source_dir: str = ""
    node_file: str = ""
    edge_file: str = ""
    connection_file: str = ""
    tllogic_file: str = ""
    route_file_names: tuple[str, ...] = ()
    netconvert_args: tuple[str, ...] = ()

    def files(self) -> ScenarioFiles:
        src = Path(self.source_dir)
        net = build_net(src, self.name, {"--node-files": self.node_file,
                                         "--edge-files": self.edge_file,
                                         "--connection-files": self.connection_file,
                                         "--tllogic-files": self.tllogic_file},
                        self.netconvert_args)
        return ScenarioFiles(str(net), tuple(str(src / r) for r in self.route_file_names))


@functools.lru_cache(maxsize=1)
def sumo_version() -> str:
    """The first line of ``sumo --version`` (``"unknown"`` if it prints nothing), cached.

    Part of every generated file's cache key (nets here, grid routes in
    :mod:`tsc_env.scenarios.grid`), so an upgrade of SUMO rebuilds them.
    """
    out = subprocess.run([sumo_binary("sumo"), "--version"], capture_output=True, text=True)
    return out.stdout.splitlines()[0] if out.stdout else "unknown"


def build_net(source_dir: Path, name: str, inputs: Mapping[str, str],
              extra_args: Sequence[str] = ()) -> Path:
    """Run netconvert on plain sources once; return the cached net file.

    The cache key hashes the sources' bytes, the options and the SUMO version, so an edit to a
    source or an upgrade of SUMO rebuilds.
    """
    digest = hashlib.sha256()
    for flag, fname in sorted(inputs.items()):
        if fname:
            digest.update(flag.encode())
            digest.update((source_dir / fname).read_bytes())
    digest.update(" ".join(extra_args).encode())
    digest.update(sumo_version().encode())
    out_dir = cache_dir() / "nets"
    target = out_dir / f"{name}-{digest.hexdigest()[:16]}.net.xml"
    if target.exists():
        return target
    out_dir.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=".net.xml", dir=out_dir)
    os.close(fd)
    cmd = [sumo_binary("netconvert")]
    for flag, fname in inputs.items():
        if fname:
            cmd += [flag, str(source_dir / fname)]
    cmd += [*list(extra_args), "--output-file", tmp]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        os.unlink(tmp)
        raise RuntimeError(f"netconvert failed for scenario {name!r}:\n{proc.stderr.strip()}")
    os.replace(tmp, target)
    return target


def parse_key_values(options: Iterable[str], values: Mapping[str, Callable[[str, str], object]],
                     bad: Callable[[str], ValueError]) -> dict:
    """``key=value`` options of a scenario name (``grid:RxC:key=value``,
    ``model.sumocfg:key=value``) -> ``{key: value}``: each key one of ``values`` and given once,
    each value ``values[key](key, raw)`` (which raises ``ValueError`` saying what is wrong with
    it); anything else raises ``bad(what)``."""
    out: dict = {}
    for opt in options:
        key, eq, raw = opt.partition("=")
        key = key.strip()
        if not eq or key not in values:
            raise bad(f"option {opt!r} is not key=value with a known key")
        if key in out:
            raise bad(f"option {key!r} is given twice")
        try:
            out[key] = values[key](key, raw)
        except ValueError as err:
            raise bad(str(err)) from None
    return out
