"""Learning curves of the plan searches against queries, every method and seed in one figure.

Reads the JSON files ``benchmarks/plan_search.py`` writes (each run's ``curve``: (queries, value)
per generation: the generation's mean waiting for NES and CMA-ES, the best member so far for
random search, all on that generation's training SUMO seed, not the held-out ones) and draws
one line per run, one colour per method, with each run's held-out result as a marker at 600.
A run that minimized another metric (``--fitness``) has its curve in other units: only its
held-out waiting is drawn (a hollow marker).

    python benchmarks/plot_plan_search.py benchmarks/results/plan_search.json \\
        benchmarks/results/plan_search_nes2.json benchmarks/results/plan_search_random.json \\
        --out docs/figures/plan_search_curves.png
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

COLOURS = {"nes": "tab:blue", "nes-snes": "tab:cyan", "nes-adam": "tab:purple",
           "nes-pairs20": "tab:olive", "cmaes": "tab:orange", "cmaes-offsets": "tab:red",
           "cmaes-tod": "tab:brown", "cmaes-tod-warm": "tab:pink", "random": "tab:gray"}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("json", nargs="+", help="plan_search.py result files")
    p.add_argument("--out", default="docs/figures/plan_search_curves.png")
    args = p.parse_args()

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    current = None
    labelled: set[str] = set()
    for path in args.json:
        data = json.loads(Path(path).read_text())
        current = current or data.get("current", {}).get("waiting_time_s", {}).get("mean")
        for run in data["runs"].values():
            m = run["method"]
            fitness = run.get("fitness", "waiting_time_s")
            name = m if fitness == "waiting_time_s" else f"{m} ({fitness})"
            label = None if name in labelled else name
            labelled.add(name)
            colour = COLOURS.get(m, "k")
            held = run["heldout"]["waiting_time_s"]["mean"]
            if fitness != "waiting_time_s":
                ax.scatter([run["budget"]], [held], facecolors="none", edgecolors=colour,
                           marker="D", s=36, zorder=3, label=label)
                continue
            q, v = zip(*run["curve"])
            ax.plot(q, v, color=colour, alpha=0.8, lw=1.2, label=label)
            ax.scatter([run["budget"]], [held], color=colour, marker="D", s=28, zorder=3)
    if current:
        ax.axhline(current, color="k", ls=":", lw=1, label=f"current plan ({current:.1f} s)")
    ax.set_xlabel("simulator queries")
    ax.set_ylabel("mean waiting per vehicle (s)")
    ax.set_ylim(top=100)
    ax.set_title("arterial5 plan search: training curves; diamonds: held-out result")
    ax.legend(fontsize=8, ncol=2)
    fig.tight_layout()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=120)
    print(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
