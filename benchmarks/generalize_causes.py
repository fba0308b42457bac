"""Why the worst goals lose on generated maps (issue 21, part 2): measured causes, per family.

Reads the output folder of ``smile-sb3 reproduce generalize`` (its ``compare/results.json``, with
every task's cost, and ``compare/options/*.zip``, every option set) and measures, per map family,
set and subgoal rule, from the exact option models (:func:`smile_sb3.option_models.option_models`
on the map's transition tensor, the options executed as the wrapper executes them):

- ``reach``: the share of an option's initiation states from which one execution ends at its
  subgoal (the rest stop at a learned termination state or are cut by ``max_option_steps``);
- ``useless``: the share of options that reach their subgoal from fewer than half of their
  initiation states;
- ``initiation``: the share of the map's free cells in an option's initiation set;
- ``stretch``: an option's expected duration over the shortest-path distance to its subgoal
  (1: the shortest path; more: detours), averaged over the initiation states that reach it;
- ``cut``: the mean probability that one execution is cut by ``max_option_steps``;
- per goal, the task cost ratio rule / Q-learning (mean over development seeds), and its
  correlation (Spearman) with the goal's shortest-path distance to the nearest subgoal
  (``rho_sub``) and to the start cell (``rho_start``), and with the number of options offered
  in the goal cell (``rho_offered``);
- ``worst_offered``: among the 10% of goals with the worst ratio, the mean number of options
  offered at the goal cell; ``all_offered``: the same over all goals.

Prints one table per family and set (markdown) and writes ``causes.json`` next to the input::

    python benchmarks/generalize_causes.py runs/generalize

Not a test; CPU: seconds per map (the option models are exact sparse propagations).
"""

from __future__ import annotations

import argparse
import json
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import spearmanr

from smile_sb3.envs import FourRoomEnv
from smile_sb3.option_models import option_models
from smile_sb3.options import OptionSet


def neighbours(P: np.ndarray) -> list[np.ndarray]:
    """The states one primitive step can reach from each state of ``P[s, a, s']``."""
    return [np.flatnonzero(P[s].sum(axis=0) > 0) for s in range(P.shape[0])]


def bfs_distances(nbrs: list[np.ndarray], sources: list[int]) -> np.ndarray:
    """Shortest-path distances (primitive steps, noiseless moves) from the nearest ``sources``."""
    n = len(nbrs)
    dist = np.full(n, np.inf)
    frontier = list(dict.fromkeys(sources))
    for s in frontier:
        dist[s] = 0
    d = 0
    while frontier:
        d += 1
        nxt = []
        for s in frontier:
            for t in nbrs[s]:
                if dist[t] == np.inf:
                    dist[t] = d
                    nxt.append(int(t))
        frontier = nxt
    return dist


def _spearman(x: np.ndarray, y: np.ndarray) -> float | None:
    if len(x) < 3 or np.ptp(x) == 0 or np.ptp(y) == 0:
        return None
    return float(spearmanr(x, y).statistic)


def map_causes(
    folder: Path, map_name: str, compare: dict[str, Any], keep: set[str] | None = None
) -> dict[str, Any]:
    """The measured causes of one map, per rule (those of ``keep``; default all)."""
    env = FourRoomEnv(map=map_name)
    P = env.transition_matrix()
    nbrs = neighbours(P)
    goals = np.asarray(compare["goals"][map_name])
    totals = compare["four_room"][map_name]["recommended"]["totals"]
    q = np.asarray(totals["q_learning"], dtype=float).mean(axis=0)  # per goal
    start_dist = bfs_distances(nbrs, [env.start_state])
    out: dict[str, Any] = {"free_cells": int(env.n_states)}
    for rule, per_dev in compare["subgoals"][map_name].items():
        if keep is not None and rule not in keep:
            continue
        reach, useless, init, stretch, cut = [], [], [], [], []
        offered = np.zeros(env.n_states)
        for dev, subgoals in enumerate(per_dev):
            options = OptionSet.load(folder / "options" / f"{map_name}_{rule}_dev{dev}.zip", None)
            models = option_models(P, options, max_option_steps=1000)
            for m, g in zip(models, subgoals, strict=True):
                starts = m.starts
                offered += starts
                if not starts.any():
                    reach.append(0.0)
                    useless.append(1.0)
                    init.append(0.0)
                    continue
                at_goal = m.termination[starts, g]
                r = float((at_goal > 0.5).mean())
                reach.append(r)
                useless.append(float(r < 0.5))
                init.append(float(starts.mean()))
                cut.append(float(m.interrupted[starts].mean()))
                d = bfs_distances(nbrs, [int(g)])[starts]
                ok = (at_goal > 0.5) & (d > 0)
                if ok.any():
                    stretch.append(float((m.duration[starts][ok] / d[ok]).mean()))
        offered /= len(per_dev)
        ratio = np.asarray(totals[rule], dtype=float).mean(axis=0) / q
        # per goal, the distance to the nearest subgoal of the nearest development seed's set
        per_seed = [bfs_distances(nbrs, [int(s) for s in sg]) for sg in per_dev]
        sub_dist = np.min(np.stack(per_seed), axis=0)[goals]
        worst = np.argsort(-ratio)[: max(1, len(ratio) // 10)]
        out[rule] = {
            "ratio_mean": float(ratio.mean()),
            "reach": float(np.mean(reach)),
            "useless": float(np.mean(useless)),
            "initiation": float(np.mean(init)),
            "stretch": float(np.mean(stretch)) if stretch else None,
            "cut": float(np.mean(cut)) if cut else None,
            "rho_sub": _spearman(sub_dist, ratio),
            "rho_start": _spearman(start_dist[goals], ratio),
            "rho_offered": _spearman(offered[goals], ratio),
            "worst_offered": float(offered[goals[worst]].mean()),
            "all_offered": float(offered[goals].mean()),
            "worst_start_dist": float(start_dist[goals[worst]].mean()),
            "all_start_dist": float(start_dist[goals].mean()),
        }
    return out


COLUMNS = (
    "ratio_mean",
    "reach",
    "useless",
    "initiation",
    "stretch",
    "cut",
    "rho_sub",
    "rho_start",
    "rho_offered",
    "worst_offered",
    "all_offered",
    "worst_start_dist",
    "all_start_dist",
)


def _fmt(v: Any) -> str:
    return "—" if v is None else f"{v:.2f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folder", type=Path, help="the --out folder of `reproduce generalize`")
    ap.add_argument("--sets", default="selection,evaluation", help="map sets to read")
    ap.add_argument("--rules", default="", help="rules to read (default: all of the run's)")
    ap.add_argument(
        "--max-cells", type=int, default=0, help="only maps with at most this many free cells"
    )
    ap.add_argument("--out", type=Path, default=None, help="the JSON file written")
    args = ap.parse_args()
    sets = args.sets.split(",")
    keep = set(args.rules.split(",")) if args.rules else None
    gen = json.loads((args.folder / "results.json").read_text())
    compare = json.loads((args.folder / "compare" / "results.json").read_text())
    per_map: dict[str, Any] = {}
    groups: dict[tuple[str, str], list[str]] = defaultdict(list)
    for rec in gen["maps"]:
        name = rec["map"]
        if rec["set"] not in sets or (args.max_cells and rec["free_cells"] > args.max_cells):
            continue
        per_map[name] = map_causes(args.folder / "compare", name, compare, keep)
        groups[(rec["family"], rec["set"])].append(name)
    summary: dict[str, Any] = {}
    for (family, set_name), names in sorted(groups.items()):
        rules = [r for r in per_map[names[0]] if r != "free_cells"]
        print(f"\n### {family}, {set_name} maps ({len(names)}): mean over maps\n")
        print("| rule | " + " | ".join(COLUMNS) + " |")
        print("|---|" + "---:|" * len(COLUMNS))
        for rule in rules:
            row = {}
            for c in COLUMNS:
                vals = [per_map[m][rule][c] for m in names if per_map[m][rule][c] is not None]
                row[c] = float(np.mean(vals)) if vals else None
            summary.setdefault(f"{family}/{set_name}", {})[rule] = row
            print(f"| {rule} | " + " | ".join(_fmt(row[c]) for c in COLUMNS) + " |")
    out = args.out or args.folder / f"causes_{'_'.join(sets)}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"per_map": per_map, "summary": summary}, indent=1) + "\n")
    print(f"\nwrote {out}")


if __name__ == "__main__":
    main()
