"""Synthetic grids ``grid:RxC`` for scaling studies, from SUMO's netgenerate and randomTrips.

``get_scenario("grid:3x4")`` is a grid of 3 rows and 4 columns of signalized intersections
(R * C agents). Optional parameters follow the size, separated by colons, e.g.
``grid:4x4:rate=400:seed=2``:

========== ======= =====================================================================
key        default meaning
========== ======= =====================================================================
rate       300     demand: vehicles per hour entering at each entry edge (2R + 2C entries)
seed       0       randomTrips seed (the demand); SUMO's own seed is the env's ``reset(seed)``
lanes      2       through lanes per direction (plus one left-turn bay at each approach)
length     200     block length in metres (between junctions; entry/exit roads as long)
duration   3600    the episode window in seconds, after a 300-s warm-up
========== ======= =====================================================================

The network: ``netgenerate --grid`` with traffic-light junctions (static programs), speed limit
13.89 m/s (50 km/h), no U-turns, ``lanes`` through lanes per direction and a 60-m left-turn bay
(``--turn-lanes 1``) on every approach. With the bay SUMO's default program has four greens per
intersection: north-south through and right (left turns may go permissively, yielding), a
protected north-south left, then the same east-west; each green is followed by a 3-s yellow.
That default program is the current fixed-time plan: greens 33, 6, 33, 6 s, a 90-s cycle.

The demand: ``randomTrips.py`` (SUMO's tool, run with this Python) with every trip starting and
ending at the fringe (``--fringe-factor max``), departure times uniformly random over
[0, 300 + duration] (``--random-depart``, ``--insertion-rate rate * (2R + 2C)``), routes by
shortest path (``--validate``, duarouter), vehicles inserted on the best lane at the maximum safe
speed. The episode window is [300, 300 + duration] after a 300-s warm-up under the base plan.

Files are built once into ``$TSC_CACHE_DIR/grids/`` in a folder keyed by a hash of the tool
command lines and the SUMO version; the build happens in a temporary folder that is renamed into
place, so concurrent workers never see half-written files. The tools' timestamps are removed from
the files' header comments, so the same parameters give byte-identical files.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from tsc_env.scenarios.base import (
    Scenario,
    ScenarioFiles,
    cache_dir,
    parse_key_values,
    sumo_version,
)
from tsc_env.simulation import sumo_binary, sumo_home

GRID_PREFIX = "grid:"
WARMUP_S = 300
TURN_BAY_M = 60
SPEED_MPS = 13.89

#: parameter -> (default, type, lower bound, upper bound or None, unit/meaning)
GRID_PARAMS: dict[str, tuple[float, type, float, float | None, str]] = {
    "rate": (300.0, float, 1.0, 3600.0, "vehicles/hour per entry edge"),
    "seed": (0, int, 0, None, "randomTrips seed"),
    "lanes": (2, int, 1, 4, "through lanes per direction"),
    "length": (200.0, float, 100.0, 2000.0, "block length, m"),
    "duration": (3600, int, 300, 86400, "episode window, s"),
}

_FORMAT = ("grid:RxC[:key=value...] with integers R, C >= 1 (rows x columns) and keys "
           + ", ".join(f"{k} ({v[4]}, default {v[0]:g})" for k, v in GRID_PARAMS.items()))

# Registered in PettingZoo's registry (``tsc/SynthGrid<R>x<C>-v0``; RESCO's grid4x4 is
# ``tsc/Grid4x4-v0``).
REGISTERED_GRIDS = ((2, 2), (3, 3), (4, 4), (6, 6))


@dataclass(frozen=True)
class GridScenario(Scenario):
    """A synthetic ``rows`` x ``cols`` grid; see the module docstring for the recipe."""

    rows: int = 1
    cols: int = 1
    rate_vph: float = 300.0
    demand_seed: int = 0
    lanes: int = 2
    length_m: float = 200.0
    duration_s: int = 3600

    @property
    def n_entries(self) -> int:
        """Entry edges at the fringe: one per row on each side, one per column top and bottom."""
        return 2 * (self.rows + self.cols)

    def files(self) -> ScenarioFiles:
        net, rou = build_grid(self.rows, self.cols, rate_vph=self.rate_vph,
                              demand_seed=self.demand_seed, lanes=self.lanes,
                              length_m=self.length_m, demand_end_s=WARMUP_S + self.duration_s)
        return ScenarioFiles(str(net), (str(rou),))


def _bad(name: str, what: str) -> ValueError:
    return ValueError(f"bad grid scenario name {name!r}: {what}; valid: {_FORMAT}")


def _param_value(key: str, raw: str) -> float | int:
    """A grid key's value, of its type within its bounds (:data:`GRID_PARAMS`), else
    ``ValueError`` naming it."""
    _, typ, lo, hi, _ = GRID_PARAMS[key]
    try:
        value = typ(raw)
    except ValueError:
        raise ValueError(f"{key}={raw!r} is not a{'n integer' if typ is int else ' number'}"
                         ) from None
    if not (value >= lo and (hi is None or value <= hi)):  # also rejects nan
        upper = "inf" if hi is None else f"{hi:g}"
        raise ValueError(f"{key}={raw} is outside [{lo:g}, {upper}]")
    return value


def parse_grid_name(name: str) -> dict:
    """``grid:RxC[:key=value...]`` -> ``{"rows", "cols", <param>: value}`` (ValueError if bad)."""
    if not name.startswith(GRID_PREFIX):
        raise _bad(name, f"it does not start with {GRID_PREFIX!r}")
    size, *options = name[len(GRID_PREFIX):].split(":")
    m = re.fullmatch(r"(\d+)[xX](\d+)", size.strip())
    if m is None:
        raise _bad(name, f"size {size!r} is not RxC with integers R and C")
    rows, cols = int(m.group(1)), int(m.group(2))
    if rows < 1 or cols < 1:
        which = f"R={rows}" if rows < 1 else f"C={cols}"
        raise _bad(name, f"size {size!r} has {which}; R and C must be >= 1")
    return {"rows": rows, "cols": cols,
            **parse_key_values(options, dict.fromkeys(GRID_PARAMS, _param_value),
                               lambda what: _bad(name, what))}


def grid_name(rows: int, cols: int, **params) -> str:
    """The canonical name: size, then the non-default parameters in a fixed order."""
    parts = [f"{GRID_PREFIX}{rows}x{cols}"]
    for key, (default, typ, *_rest) in GRID_PARAMS.items():
        value = params.get(key, default)
        if typ(value) != typ(default):
            parts.append(f"{key}={value:g}" if typ is float else f"{key}={int(value)}")
    return ":".join(parts)


def grid_scenario(name: str) -> GridScenario:
    """The scenario of a ``grid:RxC[:key=value...]`` name (ValueError naming what is valid)."""
    p = parse_grid_name(name)
    rows, cols = p.pop("rows"), p.pop("cols")
    params = {k: p.get(k, v[0]) for k, v in GRID_PARAMS.items()}
    canonical = grid_name(rows, cols, **params)
    env_id = (f"tsc/SynthGrid{rows}x{cols}-v0" if canonical == grid_name(rows, cols)
              else f"tsc/SynthGrid-{canonical[len(GRID_PREFIX):].replace(':', '-')}-v0")
    duration = int(params["duration"])
    return GridScenario(
        name=canonical, env_id=env_id,
        description=(f"synthetic {rows}x{cols} grid (netgenerate), {params['rate']:g} veh/h per "
                     f"entry, {int(params['lanes'])} lanes + left bay, {params['length']:g}-m "
                     f"blocks, demand seed {int(params['seed'])}, 90-s default plan"),
        begin_s=WARMUP_S, end_s=WARMUP_S + duration, warmup_s=WARMUP_S,
        rows=rows, cols=cols, rate_vph=float(params["rate"]), demand_seed=int(params["seed"]),
        lanes=int(params["lanes"]), length_m=float(params["length"]), duration_s=duration)


def _netgenerate_args(rows: int, cols: int, lanes: int, length_m: float) -> list[str]:
    return ["--grid", "--grid.x-number", str(cols), "--grid.y-number", str(rows),
            "--grid.length", f"{length_m:g}", "--grid.attach-length", f"{length_m:g}",
            "--default.lanenumber", str(lanes), "--default.speed", f"{SPEED_MPS:g}",
            "--turn-lanes", "1", "--turn-lanes.length", str(TURN_BAY_M),
            "--default.junctions.type", "traffic_light", "--tls.default-type", "static",
            "--no-turnarounds", "true", "--seed", "0", "--output-file", "grid.net.xml"]


def _random_trips_args(rate_total: float, seed: int, end_s: int) -> list[str]:
    return ["-n", "grid.net.xml", "-o", "grid.trips.xml", "-r", "grid.rou.xml",
            "-b", "0", "-e", str(end_s), "--insertion-rate", f"{rate_total:g}",
            "--random-depart", "--fringe-factor", "max", "--seed", str(seed), "--validate",
            "--trip-attributes", 'departLane="best" departSpeed="max"']


_TIMESTAMP = re.compile(rb"<!-- generated on [^\n]*? by ")


def _strip_timestamps(path: Path) -> None:
    """Drop the tools' ``generated on <time>`` from header comments (byte-identical rebuilds)."""
    data = path.read_bytes()
    path.write_bytes(_TIMESTAMP.sub(b"<!-- generated by ", data))


def _run(cmd: list[str], cwd: Path, what: str) -> None:
    env = {**os.environ, "SUMO_HOME": sumo_home()}
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, env=env)
    if proc.returncode != 0:
        raise RuntimeError(f"{what} failed ({' '.join(cmd)}):\n"
                           f"{(proc.stderr or proc.stdout).strip()[-2000:]}")


def build_grid(rows: int, cols: int, *, rate_vph: float = 300.0, demand_seed: int = 0,
               lanes: int = 2, length_m: float = 200.0,
               demand_end_s: int = WARMUP_S + 3600) -> tuple[Path, Path]:
    """Build (once) the net and routes of a grid; return their cached paths.

    Keyed by the exact tool arguments and the SUMO version; built in a temporary folder renamed
    into place (atomic: a concurrent builder that loses the race discards its own copy).
    """
    net_args = _netgenerate_args(rows, cols, lanes, length_m)
    trip_args = _random_trips_args(rate_vph * 2 * (rows + cols), demand_seed, demand_end_s)
    digest = hashlib.sha256("\0".join(
        ["netgenerate", *net_args, "randomTrips", *trip_args, sumo_version()]).encode())
    out_dir = cache_dir() / "grids"
    target = out_dir / f"grid{rows}x{cols}-{digest.hexdigest()[:16]}"
    net, rou = target / "grid.net.xml", target / "grid.rou.xml"
    if net.exists() and rou.exists():
        return net, rou
    out_dir.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=out_dir))
    try:
        _run([sumo_binary("netgenerate"), *net_args], tmp, f"netgenerate ({rows}x{cols} grid)")
        tool = Path(sumo_home()) / "tools" / "randomTrips.py"
        _run([sys.executable, str(tool), *trip_args], tmp, f"randomTrips ({rows}x{cols} grid)")
        for f in tmp.iterdir():
            if f.name not in ("grid.net.xml", "grid.rou.xml"):
                f.unlink()
        for f in (tmp / "grid.net.xml", tmp / "grid.rou.xml"):
            _strip_timestamps(f)
        try:
            os.rename(tmp, target)
        except OSError:  # another worker finished first: its files are the same
            if not (net.exists() and rou.exists()):
                raise
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return net, rou


GRID_SCENARIOS = tuple(grid_scenario(f"{GRID_PREFIX}{r}x{c}") for r, c in REGISTERED_GRIDS)
