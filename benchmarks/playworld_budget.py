"""The Playworld's development budget, chosen on selection seeds (issue 21, part 3).

Each variant is one ``smile-sb3 reproduce playworld`` run with its own development budget
(``--babbling-episodes``, ``--acquisition-episodes``, ``--max-skills``); the selection runs use
``--base-seed 1000`` (development and task seeds that no committed Playworld result uses), the
evaluation runs the committed results' ``--base-seed 0``. The criterion, the issue's own measure:
the mean over seeds of Q-learning's total primitive steps over SMILe's at the end of task 5 with
the development counted (``final_ratio_q_over_smile``); higher is better. Q-learning's totals
must be identical across the runs of one set (checked: Q-learning does not depend on SMILe's
development, so the variants are paired). Also per variant: the development steps, SMILe's
stage-two steps and Q-learning over SMILe's stage two alone (the ratio if development were
free: the ceiling of any cheaper development with the same skills). Writes ``results.json`` and
``table.md`` and prints the table::

    smile-sb3 reproduce playworld --seeds 5 --base-seed 1000 --jobs 2 --no-progress \\
        --babbling-episodes 10 --acquisition-episodes 200 --out runs/pw_sel_b10_a200_k6
    # ... one run per variant (and the chosen one, and the default, with --base-seed 0), then
    python benchmarks/playworld_budget.py --selection runs/pw_sel_* \\
        --evaluation runs/pw_eval_* --out benchmarks/results/playworld_budget
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

BUDGET = ("babbling_episodes", "acquisition_episodes", "max_skills")
DEFAULT = {"babbling_episodes": 50, "acquisition_episodes": 200, "max_skills": 6}


def _row(folder: Path) -> dict[str, Any]:
    res = json.loads((folder / "results.json").read_text())
    agg, cfg = res["aggregate"], res["config"]
    q, stage_two = agg["q_total"]["mean"], agg["smile_stage_two_total"]["mean"]
    ratio = agg["final_ratio_q_over_smile"]
    return {
        "folder": folder.name,
        **{k: cfg[k] for k in BUDGET},
        "base_seed": cfg["base_seed"],
        "seeds": cfg["seeds"],
        "development_steps": agg["development_steps"]["mean"],
        "n_skills": agg["n_skills"]["mean"],
        "smile_stage_two_total": stage_two,
        "q_total": q,
        "q_total_per_seed": agg["q_total"]["per_seed"],
        "ratio_with_development": ratio["mean"],
        "ratio_with_development_ci95": ratio["ci95"],
        "ratio_stage_two_only": q / stage_two,
    }


def _set(folders: list[Path], name: str) -> list[dict[str, Any]]:
    rows = [_row(f) for f in folders]
    if len({(r["base_seed"], r["seeds"]) for r in rows}) > 1:
        raise SystemExit(f"{name}: the runs have different base seeds or seed counts")
    if len({tuple(r.pop("q_total_per_seed")) for r in rows}) > 1:
        raise SystemExit(f"{name}: Q-learning's totals differ between the runs: not paired")
    return sorted(rows, key=lambda r: [-r[k] for k in BUDGET])


def _table(rows: list[dict[str, Any]], chosen: dict[str, int] | None) -> list[str]:
    lines = [
        "| babbling episodes | acquisition episodes | max skills | development steps | "
        "SMILe stage two | Q / SMILe, development counted [95% CI] | Q / SMILe stage two |",
        "|---:|---:|---:|---:|---:|---|---:|",
    ]
    for r in rows:
        budget = {k: r[k] for k in BUDGET}
        mark = " (chosen)" if budget == chosen else " (default)" if budget == DEFAULT else ""
        lo, hi = r["ratio_with_development_ci95"]
        lines.append(
            f"| {r['babbling_episodes']}{mark} | {r['acquisition_episodes']} | {r['max_skills']} "
            f"| {r['development_steps']:,.0f} | {r['smile_stage_two_total']:,.0f} "
            f"| {r['ratio_with_development']:.2f} [{lo:.2f}, {hi:.2f}] "
            f"| {r['ratio_stage_two_only']:.2f} |"
        )
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--selection", type=Path, nargs="+", required=True)
    ap.add_argument("--evaluation", type=Path, nargs="*", default=[])
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()
    selection = _set(args.selection, "selection")
    best = max(selection, key=lambda r: r["ratio_with_development"])
    chosen = {k: best[k] for k in BUDGET}
    evaluation = _set(args.evaluation, "evaluation") if args.evaluation else []
    result = {
        "criterion": "mean over the selection seeds of Q / SMILe at the end of task 5 with "
        "the development counted (higher is better)",
        "chosen": chosen,
        "selection": selection,
        "evaluation": evaluation,
    }
    lines = ["# The Playworld's development budget (benchmarks/playworld_budget.py)", ""]
    for name, rows in (("Selection", selection), ("Evaluation", evaluation)):
        if rows:
            lines += [
                f"{name} seeds (--base-seed {rows[0]['base_seed']}, {rows[0]['seeds']} seeds; "
                f"Q-learning's total {rows[0]['q_total']:,.0f}):",
                "",
                *_table(rows, chosen),
                "",
            ]
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "results.json").write_text(json.dumps(result, indent=1, sort_keys=True) + "\n")
    (args.out / "table.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
