"""How well the validation seeds rank offline controllers: every policy evaluated on both the
validation seeds and the held-out seeds, its two mean waitings side by side, and their
correlation.

What it reads: the validation means that ``benchmarks/offline_ablation.py`` keeps per run
(``RUN/evals.json``, keyed ``ITERATION|SEEDS``, the checkpoint ``RUN/policy-ITERATION.pt``) and
``tsc bench`` results (``results.json``) on either seed set, matched by the policy's path. A
policy counts when it has all three seeds of both sets. Nothing is simulated.

Why: the project's protocol chooses every setting on validation seeds 20000-20002 and reports on
held-out 10000-10002. When the variants compared differ by less than the seeds' noise, the
choice is made on noise; this shows at what spread of validation waiting the ranking carries
over to the held-out seeds and where it stops (docs/research/offline-log.md, "How well the
validation seeds rank the controllers").

How to run (repository root)::

    python benchmarks/validation_vs_heldout.py --runs 'runs/**/evals.json' \\
        --heldout 'runs/s*/b-*heldout/results.json' --validation runs/s21/swa-val/results.json \\
        --json benchmarks/results/offline_validation_vs_heldout.json
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import statistics as st
from collections import defaultdict
from pathlib import Path

import numpy as np
from common import stamp, write_json

from tsc_env.seeds import HELDOUT_SEEDS, VALIDATION_SEEDS


def bench_means(patterns: list[str], seeds: tuple[int, ...], scenario: str
                ) -> dict[str, float]:
    """Mean waiting over ``seeds`` of each controller on ``scenario`` in the ``tsc bench``
    results matched by ``patterns`` (controllers without every seed are left out)."""
    per: dict[str, dict[int, float]] = defaultdict(dict)
    for pattern in patterns:
        for path in glob.glob(pattern, recursive=True):
            for e in json.loads(Path(path).read_text())["episodes"].values():
                if e["scenario"] == scenario and e["seed"] in seeds:
                    per[e["controller"]][e["seed"]] = e["waiting_time_s"]
    return {c: st.mean(v[s] for s in seeds) for c, v in per.items() if set(seeds) <= set(v)}


def ablation_means(patterns: list[str], seeds: tuple[int, ...]) -> dict[str, float]:
    """Validation means kept by ``offline_ablation.py`` runs, as ``policy:RUN/policy-N.pt``."""
    key = ",".join(map(str, seeds))
    out = {}
    for pattern in patterns:
        for path in glob.glob(pattern, recursive=True):
            run = os.path.dirname(path)
            for k, v in json.loads(Path(path).read_text()).items():
                it, _, on = k.partition("|")
                if on == key:
                    out[f"policy:{run}/policy-{int(it):06d}.pt"] = float(v)
    return out


def _corr(a: np.ndarray, b: np.ndarray) -> dict[str, float]:
    """Pearson's r of the means and of their ranks (Spearman's; ties, rare in float means,
    ranked in order)."""
    def rank(x):
        return np.argsort(np.argsort(x))
    return {"pearson": float(np.corrcoef(a, b)[0, 1]),
            "spearman": float(np.corrcoef(rank(a), rank(b))[0, 1])}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", nargs="*", default=["runs/**/evals.json"],
                   help="globs of offline_ablation.py's evals.json files (validation means)")
    p.add_argument("--heldout", nargs="+", required=True, help="globs of tsc bench results.json")
    p.add_argument("--validation", nargs="*", default=[],
                   help="globs of tsc bench results.json on the validation seeds")
    p.add_argument("--scenario", default="arterial5",
                   help="the scenario of the bench episodes (offline_ablation.py's default)")
    p.add_argument("--below", type=float, nargs="*", default=[44.6, 45.0],
                   help="also the correlation among policies below these validation means (s)")
    p.add_argument("--json", default="benchmarks/results/offline_validation_vs_heldout.json")
    args = p.parse_args(argv)
    val = ablation_means(args.runs, VALIDATION_SEEDS)
    val |= bench_means(args.validation, VALIDATION_SEEDS, args.scenario)
    held = bench_means(args.heldout, HELDOUT_SEEDS, args.scenario)
    both = sorted((val[c], held[c], c) for c in held if c in val)
    if len(both) < 3:
        raise SystemExit(f"{len(both)} policies have both seed sets; need at least 3")
    V, H = np.array([b[0] for b in both]), np.array([b[1] for b in both])
    subsets = {"all": {"policies": len(both), **_corr(V, H)}}
    for cut in args.below:
        m = cut > V
        if m.sum() >= 3:
            subsets[f"validation_below_{cut}"] = {
                "policies": int(m.sum()), **_corr(V[m], H[m]),
                "heldout_mean": float(H[m].mean()), "heldout_sd": float(H[m].std()),
                "heldout_min": float(H[m].min()), "heldout_max": float(H[m].max())}
    for v, h, c in both:
        print(f"{v:6.2f} {h:6.2f}  {c}")
    for name, s in subsets.items():
        print(name, ", ".join(f"{k} {x:.2f}" if isinstance(x, float) else f"{k} {x}"
                              for k, x in s.items()))
    write_json(args.json, {**stamp(), "validation_seeds": list(VALIDATION_SEEDS),
                           "heldout_seeds": list(HELDOUT_SEEDS), "correlation": subsets,
                           "policies": [{"policy": c, "validation_waiting_s": v,
                                         "heldout_waiting_s": h} for v, h, c in both]})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
