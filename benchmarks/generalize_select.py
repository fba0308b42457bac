"""Choosing SMILe's settings for generated maps on the selection maps only (issue 21, part 2).

Each variant is one ``smile-sb3 reproduce compare --rules smile`` run over the selection maps of
``reproduce generalize`` (the same maps, goals, development and task seeds: a map's results do not
depend on the other maps or rules of a run), with one ``--four-room-kwargs``; the reference is the
SMILe column of the generalize run itself (compare's option termination, ``subgoal``). The
criterion, fixed before the runs: the mean over the selection maps of SMILe/Q's mean ratio;
lower is better. Q-learning's totals must be identical across the runs (checked: the variants are
paired). Writes ``results.json`` (per variant and map the ratios, per family the means over maps,
the criterion, the choice) and prints a markdown table::

    MAPS=rooms:0,rooms:1,rooms:2,rooms:3,rooms:4,maze:0,...,open:4   # the selection maps
    smile-sb3 reproduce compare --rules smile --maps $MAPS --learners recommended --goals 300 \\
        --seeds 5 --no-playworld --no-diffusion --no-figures --jobs 2 \\
        --four-room-kwargs '{"option_termination": "learned"}' --out runs/sel_learned
    # ... one run per variant, then
    python benchmarks/generalize_select.py --generalize runs/generalize \\
        learned=runs/sel_learned reaching=runs/sel_reaching ... \\
        --out benchmarks/results/generalize_selection

Later variants join earlier ones without re-running them: ``--generalize`` may be the committed
``benchmarks/results/generalize`` (its results.json holds the per-map SMILe ratios and
Q-learning's mean and max, which the pairing check then compares), and ``--previous`` an
earlier output of this script, whose variants are carried over unchanged::

    python benchmarks/generalize_select.py --generalize benchmarks/results/generalize \\
        --previous benchmarks/results/generalize_selection/results.json \\
        --rule smile_betweenness "learned + smile_betweenness=runs/sel_learned_sb" \\
        --out benchmarks/results/generalize_selection
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

LEARNER = "recommended"
Q = "q_learning"
FLAGS = ("skills", "babbling_episodes", "acquisition_episodes", "episodes", "goals", "seeds")


def _ratios(
    res: dict[str, Any], maps: list[str], rule: str = "smile"
) -> dict[str, dict[str, float]]:
    out = {}
    for m in maps:
        s = res["four_room"][m][LEARNER]["summary"][rule]
        out[m] = {"ratio_mean": float(s["ratio_mean"]), "ratio_max": float(s["ratio_max"])}
    return out


def _q(res: dict[str, Any], m: str) -> tuple[float, float]:
    """Q-learning's mean and max cost on map ``m`` of a compare run (they pair the variants)."""
    q = res["four_room"][m][LEARNER]["summary"]["q_learning"]
    return float(q["mean"]), float(q["max"])


def _reference(folder: Path, maps: list[str]) -> tuple[dict[str, Any], dict[str, Any]]:
    """The SMILe ratios and Q-learning's (mean, max) per selection map of a generalize run:
    from its ``compare/results.json`` if the run folder is here, else from its results.json."""
    full = folder / "compare" / "results.json"
    if full.exists():
        ref = json.loads(full.read_text())
        return _ratios(ref, maps), {m: _q(ref, m) for m in maps}
    recs = {r["map"]: r for r in json.loads((folder / "results.json").read_text())["maps"]}
    ratios = {
        m: {k: float(recs[m]["rules"]["smile"][k]) for k in ("ratio_mean", "ratio_max")}
        for m in maps
    }
    return ratios, {m: (float(recs[m][Q]["mean"]), float(recs[m][Q]["max"])) for m in maps}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--generalize", type=Path, required=True, help="the generalize run's --out")
    ap.add_argument("--previous", type=Path, help="an earlier results.json of this script")
    ap.add_argument("variants", nargs="*", help="NAME=FOLDER of each compare run")
    ap.add_argument(
        "--rule", default="smile", help="the compare column the variants' SMILe is (--rules)"
    )
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()
    gen = json.loads((args.generalize / "results.json").read_text())
    maps = [r["map"] for r in gen["maps"] if r["set"] == "selection"]
    ref_ratios, q_ref = _reference(args.generalize, maps)
    runs: dict[str, Any] = {
        "subgoal (compare's)": {"rule": "smile", "kwargs": {}, "maps": ref_ratios}
    }
    if args.previous is not None:
        old = json.loads(args.previous.read_text())
        if old["selection_maps"] != maps:
            raise SystemExit(f"{args.previous}: other selection maps than {args.generalize}")
        for name, v in old["variants"].items():
            runs[name] = {
                "rule": v.get("rule", "smile"),
                **{k: v[k] for k in ("flags", "kwargs", "maps") if k in v},
            }
    for item in args.variants:
        name, _, folder = item.partition("=")
        if not name or not folder or name in runs:
            raise SystemExit(f"variants must be distinct NAME=FOLDER items, got {item!r}")
        res = json.loads((Path(folder) / "results.json").read_text())
        for m in maps:
            if _q(res, m) != q_ref[m]:
                raise SystemExit(f"{folder}: Q-learning's mean / max on {m} differ: not paired")
        flags = {  # the protocol's own settings a variant changed (--babbling-episodes 25)
            k: res["config"][k]
            for k in FLAGS
            if k in res["config"] and res["config"][k] != gen["config"].get(k)
        }
        runs[name] = {
            "rule": args.rule,
            **({"flags": flags} if flags else {}),
            "kwargs": res["config"]["four_room_kwargs"],
            "maps": _ratios(res, maps, args.rule),
        }
    families = list(dict.fromkeys(m.split(":")[0] for m in maps))  # in map order
    for v in runs.values():
        v["families"] = {
            f: {
                k: float(np.mean([v["maps"][m][k] for m in maps if m.startswith(f + ":")]))
                for k in ("ratio_mean", "ratio_max")
            }
            for f in families
        }
        v["criterion"] = float(np.mean([v["maps"][m]["ratio_mean"] for m in maps]))
    chosen = min(runs, key=lambda k: runs[k]["criterion"])
    result = {
        "experiment": "generalize_selection",
        "criterion": "mean over the selection maps of SMILe/Q's mean ratio (lower is better)",
        "selection_maps": maps,
        "config": gen["config"],
        "variants": runs,
        "chosen": chosen,
    }
    args.out.mkdir(parents=True, exist_ok=True)
    tmp = args.out / "results.json.tmp"
    tmp.write_text(json.dumps(result, indent=1) + "\n")
    tmp.replace(args.out / "results.json")
    print("| variant | " + " | ".join(families) + " | criterion |")
    print("|---|" + "---|" * (len(families) + 1))
    for name, v in runs.items():
        cells = [
            f"{v['families'][f]['ratio_mean']:.3f} ({v['families'][f]['ratio_max']:.2f})"
            for f in families
        ]
        print(f"| {name} | " + " | ".join(cells) + f" | {v['criterion']:.3f} |")
    print(f"chosen: {chosen}")


if __name__ == "__main__":
    main()
