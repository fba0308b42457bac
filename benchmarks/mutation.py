"""Mutation testing of the core modules with mutmut (issue 25, part 3). Prints figures; not a test.

Run (from the repository root, with ``pip install -e ".[dev,mutation]"``)::

    python benchmarks/mutation.py --modules all --jobs 2

``--modules`` takes ``all`` or a comma-separated list of the keys of ``MODULES`` below
(``interest``, ``model``, ``options``, ``buffers``, ``tabular``, ``engine_learner``, ``skills``,
``wrappers``). For each module, one at a time, it

1. copies the package into ``mutants/<module>/`` (git-ignored; ``envs/`` and ``callbacks/`` go back
   under ``smile_sb3/`` as they are installed, so the copy imports without the editable finder),
   with ``tests/`` and a ``pyproject.toml`` whose ``[tool.mutmut]`` is the repository's table plus
   the module's ``only_mutate`` and its own tests (``MODULES``: the test files that cover it, slow
   ones deselected, and the module's doctests);
2. runs ``nice -n 10 python -m mutmut run --max-children JOBS`` there (mutmut copies that tree once
   more into ``mutants/<module>/mutants/`` and runs the tests in there, so nothing the tests write
   lands in the checkout); mutmut runs, for each mutant, only the selected tests that call the
   mutated function, and stops at the first failure;
3. reads mutmut's verdicts and writes ``benchmarks/results/mutation/results.json`` (merged: a run
   over some modules keeps the others' entries) and ``report.md``.

What it measures, per module: mutants (all that mutmut generates, string-literal mutations off, see
``DISABLED``), killed (a selected test failed), timeout (the tests ran past mutmut's limit: counted
as detected), survived (the tests passed), no tests (no selected test calls the mutated function:
counted as not detected), equivalent (listed, with the argument, in
``benchmarks/results/mutation/equivalent.toml``, keyed by the mutant's name) and the kill rate
``(killed + timeout) / (mutants - equivalent)``. An entry of ``equivalent.toml`` whose mutant was
killed, or no longer exists, is reported as stale. ``--label before`` writes ``before.json``
instead of ``results.json`` (the rates measured before the mutant-killing tests of
tests/test_mutants_*.py were written; the report shows both).

Time: see the report (``seconds`` per module, on the 2-core machine that produced it).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "results" / "mutation"
WORK = ROOT / "mutants"

# mutmut's string mutations (``"x"`` -> ``"XXxXX"``, case swaps): in these modules they hit error
# messages and log keys, whose wording is not the behaviour the issue asks to pin down.
DISABLED = ["string.wrap", "string.lower", "string.upper"]


# Each mutant's test run is a pytest.main() in a process forked from one that imported torch, scipy
# and gymnasium: the plugins that gc.collect() at the end of every session (unraisableexception,
# threadexception) took 2 of its 4 seconds, and loading every installed plugin (entry points)
# another half second. They are off (PYTEST_DISABLE_PLUGIN_AUTOLOAD=1 and these -p flags), with
# hypothesis's plugin loaded by name; nothing here decides a verdict.
PYTEST_ARGS = [
    "-p",
    "no:cacheprovider",
    "-p",
    "no:unraisableexception",
    "-p",
    "no:threadexception",
    "-p",
    "_hypothesis_pytestplugin",
]


@dataclass(frozen=True)
class Module:
    """One module (or package) to mutate, with the tests that cover it."""

    paths: list[str]  # files mutated, relative to the repository root (under smile_sb3/)
    tests: list[str]  # pytest arguments selecting its tests (files, doctest modules, --deselect)
    extra: dict[str, Any] = field(default_factory=dict)  # more [tool.mutmut] keys for this module


def _deselect(*ids: str) -> list[str]:
    return [arg for node in ids for arg in ("--deselect", node)]


# mutmut's copy of a module holds every mutant as a function with the original's docstring, so
# --doctest-modules collects each doctest once per mutant: this keeps the original's only
NO_MUTANT_DOCTESTS = ["-k", "not __mutmut_"]


MODULES: dict[str, Module] = {
    "interest": Module(
        ["smile_sb3/interest.py"],
        ["tests/test_interest.py", "tests/test_mutants_interest.py", "smile_sb3/interest.py"],
    ),
    "model": Module(
        ["smile_sb3/model.py"],
        ["tests/test_model.py", "tests/test_mutants_model.py", "smile_sb3/model.py"],
    ),
    "options": Module(
        ["smile_sb3/options.py"],
        [
            "tests/test_options_io.py",
            "tests/test_mutants_options.py",
            "smile_sb3/options.py",
            *NO_MUTANT_DOCTESTS,
            # subprocesses (a fresh interpreter does not see the mutant) / slow
            *_deselect(
                "tests/test_options_io.py::test_network_kind_loads_after_import_smile_sb3_alone",
            ),
        ],
    ),
    "buffers": Module(
        ["smile_sb3/smdp_dqn/buffers.py"],
        [
            "tests/test_smdp_dqn.py",
            "tests/test_mutants_buffers.py",
            "smile_sb3/smdp_dqn/buffers.py",
            *NO_MUTANT_DOCTESTS,
            *_deselect(
                "tests/test_smdp_dqn.py::test_subproc_vec_env_with_fake_wrapper",
                "tests/test_smdp_dqn.py::test_subproc_vec_env_with_options_wrapper",
            ),
        ],
    ),
    "tabular": Module(
        ["smile_sb3/tabular.py"],
        [
            "tests/test_tabular.py",
            "tests/test_intra_option.py",
            "tests/test_interruption.py",
            "tests/test_epsilon.py",
            "tests/test_mutants_tabular.py",
            "smile_sb3/tabular.py",
            *NO_MUTANT_DOCTESTS,
        ],
    ),
    "engine_learner": Module(
        ["smile_sb3/engine/learner.py"],
        [
            "tests/test_engine.py",
            "tests/test_epsilon.py",
            "tests/test_mutants_engine_learner.py",
            "smile_sb3/engine/learner.py",
            *NO_MUTANT_DOCTESTS,
        ],
    ),
    "skills": Module(
        ["smile_sb3/skills/*"],
        [
            "tests/test_skills.py",
            "tests/test_fa_skills.py",
            "tests/test_mutants_skills.py",
            "smile_sb3/skills",
            *NO_MUTANT_DOCTESTS,
        ],
    ),
    "wrappers": Module(
        ["smile_sb3/wrappers/*"],
        [
            "tests/test_wrappers.py",
            "tests/test_one_hot.py",
            "tests/test_minigrid.py",
            "tests/test_options_envs.py",
            "tests/test_mutants_wrappers.py",
            "smile_sb3/wrappers",
            *NO_MUTANT_DOCTESTS,
            *_deselect(
                "tests/test_options_envs.py::test_smdp_dqn_trains_over_options",
                # whole programs on MiniGrid (a SMILe development, the CLI's develop / train, a
                # fresh interpreter, a rendered figure): 3-10 s each under load and reached by
                # every MiniGridState function, so each survivor there cost over a minute; what
                # the wrapper does in them is tested directly (test_minigrid.py,
                # test_mutants_wrappers.py). Deselecting a test can only lower the kill rate
                "tests/test_minigrid.py::test_smile_same_seed_same_options_and_skip_obs_is_invisible",
                "tests/test_minigrid.py::test_smile_entry_point_and_interest_layout",
                "tests/test_minigrid.py::test_package_imports_without_minigrid",
                "tests/test_minigrid.py::test_plot_states_on_minigrid_rendering",
                "tests/test_minigrid.py::test_cli_develop_says_it_wrapped",
                "tests/test_minigrid.py::test_cli_train_with_options",
                "tests/test_one_hot.py::test_smdp_dqn_on_tuple_observations_names_the_wrapper",
            ),
        ],
    ),
}


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"no TOML for {value!r}")


def _pyproject_for(module: Module) -> str:
    """The repository's pyproject.toml with its [tool.mutmut] table specialised to `module`."""
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    base = tomllib.loads(text)["tool"]["mutmut"]
    lines, skipping = [], False
    for line in text.splitlines():
        if line.startswith("["):
            skipping = line.strip() == "[tool.mutmut]"
        if not skipping:
            lines.append(line)
    table = {
        **base,
        "only_mutate": module.paths,
        "pytest_add_cli_args_test_selection": module.tests,
        "pytest_add_cli_args": PYTEST_ARGS,
        "disable_mutation_types": DISABLED,
        **module.extra,
    }
    lines.append("\n[tool.mutmut]")
    lines += [f"{key} = {_toml_value(value)}" for key, value in table.items()]
    return "\n".join(lines) + "\n"


def _copy_tree(src: Path, dst: Path) -> None:
    shutil.copytree(
        src, dst, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"), dirs_exist_ok=True
    )


def prepare(key: str, module: Module, fresh: bool) -> Path:
    """mutants/<key>/: the package as installed, tests/, pyproject.toml for `module`.

    Without `fresh`, an existing mutants/<key>/ is updated in place, so mutmut re-tests only what
    changed (its cache keeps the verdicts of untouched functions and re-tests survivors that new
    tests now reach); `fresh` (or a first run) starts from scratch.
    """
    work = WORK / key
    if fresh and work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True, exist_ok=True)
    _copy_tree(ROOT / "smile_sb3", work / "smile_sb3")
    _copy_tree(ROOT / "envs", work / "smile_sb3" / "envs")
    _copy_tree(ROOT / "callbacks", work / "smile_sb3" / "callbacks")
    _copy_tree(ROOT / "tests", work / "tests")
    for arg in module.tests:
        # tests/test_mutants_<key>.py is in the selection from the first run on (an empty file
        # until it is written), so adding it later does not change mutmut's configuration
        # fingerprint, which would throw away every cached verdict
        if arg.startswith("tests/test_mutants_") and not (ROOT / arg).exists():
            (work / arg).write_text('"""Placeholder (benchmarks/mutation.py)."""\n')
    (work / "pyproject.toml").write_text(_pyproject_for(module), encoding="utf-8")
    return work


def run_mutmut(key: str, work: Path, jobs: int) -> float:
    log = WORK / f"{key}.log"
    cmd = ["nice", "-n", "10", sys.executable, "-m", "mutmut", "run", "--max-children", str(jobs)]
    env = {
        **os.environ,
        "PYTHONDONTWRITEBYTECODE": "1",
        "MPLBACKEND": "Agg",
        "PYTEST_DISABLE_PLUGIN_AUTOLOAD": "1",
        # mutmut forks each mutant's test process from one that has run torch: with torch's
        # OpenMP thread pool started there, the child hangs in its first parallel op (a
        # Linear.forward of SMDPDQN's training) until the timeout, and a survivor is counted
        # as a timeout (detected); with one thread torch never starts the pool
        "OMP_NUM_THREADS": "1",
        "MKL_NUM_THREADS": "1",
    }
    t = time.perf_counter()
    with open(log, "w", encoding="utf-8") as f:
        proc = subprocess.run(cmd, cwd=work, stdout=f, stderr=subprocess.STDOUT, env=env)
    seconds = time.perf_counter() - t
    if proc.returncode != 0:
        tail = log.read_text(encoding="utf-8", errors="replace")[-3000:]
        raise SystemExit(f"mutmut failed on {key} (exit {proc.returncode}); log {log}:\n{tail}")
    return seconds


def _status(exit_code: int | None) -> str:
    from mutmut.stats import status_by_exit_code

    return str(status_by_exit_code[exit_code])


def collect(key: str, work: Path, equivalent: dict[str, str]) -> dict[str, Any]:
    """mutmut's verdicts for `key`, with the diff of every mutant not killed."""
    cwd = Path.cwd()
    os.chdir(work)
    try:
        from mutmut import configuration
        from mutmut.mutation.diff_apply import get_diff_for_mutant

        configuration.reset_config()
        status_by_name: dict[str, str] = {}
        path_by_name: dict[str, str] = {}
        for meta in sorted((work / "mutants").rglob("*.py.meta")):
            rel = meta.relative_to(work / "mutants").as_posix()[: -len(".meta")]
            for name, code in json.loads(meta.read_text(encoding="utf-8"))[
                "exit_code_by_key"
            ].items():
                status_by_name[name] = _status(code)
                path_by_name[name] = rel
        not_killed = {}
        for name, status in sorted(status_by_name.items()):
            if status in ("killed", "timeout"):
                continue
            diff = get_diff_for_mutant(name, path=path_by_name[name])
            not_killed[name] = {
                "status": status,
                "diff": "\n".join(
                    line
                    for line in diff.splitlines()
                    if line[:1] in "+-" and not line.startswith(("+++", "---"))
                ),
            }
    finally:
        os.chdir(cwd)
    counts = {s: 0 for s in ("killed", "timeout", "survived", "no tests", "other")}
    for status in status_by_name.values():
        counts[status if status in counts else "other"] += 1
    entry = {
        "mutants": len(status_by_name),
        "killed": counts["killed"],
        "timeout": counts["timeout"],
        "survived": counts["survived"],
        "no_tests": counts["no tests"],
        "other": counts["other"],
        "not_killed": not_killed,
    }
    return apply_equivalent(entry, equivalent)


def apply_equivalent(entry: dict[str, Any], equivalent: dict[str, str]) -> dict[str, Any]:
    """Set ``equivalent``, ``kill_rate`` and ``stale_equivalent`` of a module's entry from the
    module's table of equivalent.toml (mutants listed there that were not killed)."""
    equiv = [n for n in equivalent if n in entry["not_killed"]]
    total, detected = entry["mutants"], entry["killed"] + entry["timeout"]
    entry["equivalent"] = len(equiv)
    entry["kill_rate"] = detected / (total - len(equiv)) if total > len(equiv) else 1.0
    entry["stale_equivalent"] = sorted(n for n in equivalent if n not in entry["not_killed"])
    return entry


def load_equivalent() -> dict[str, dict[str, str]]:
    path = OUT / "equivalent.toml"
    if not path.exists():
        return {}
    return {k: dict(v) for k, v in tomllib.loads(path.read_text(encoding="utf-8")).items()}


def _fmt_rate(entry: dict[str, Any] | None) -> str:
    return "—" if entry is None else f"{100 * entry['kill_rate']:.1f}%"


def write_report(results: dict[str, Any], before: dict[str, Any]) -> None:
    equivalent = load_equivalent()
    mods = results.get("modules", {})
    lines = [
        "# Mutation testing (mutmut)",
        "",
        "Written by `python benchmarks/mutation.py --modules all --jobs 2` (see its docstring and",
        "docs/testing.md); do not edit by hand. Kill rate = (killed + timeout) / (mutants −",
        "equivalent); `no tests` (no selected test calls the function) counts as not killed.",
        f"String-literal mutations are off ({', '.join(DISABLED)}).",
        "",
        f"mutmut {results.get('mutmut', '?')}, Python {results.get('python', '?')}, "
        f"--jobs {results.get('jobs', '?')}.",
        "",
        "`seconds`: the last run (a re-run re-tests only what changed); `full run`: the run",
        "that measured `before`, from scratch.",
        "",
        "| module | mutants | killed | timeout | survived | no tests | equivalent | kill rate "
        "| before | seconds | full run |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for key in MODULES:
        e, b = mods.get(key), before.get(key)
        full = f"{b['seconds']:.0f}" if b else ""
        if e is None:
            lines.append(f"| {key} | not run | | | | | | | {_fmt_rate(b)} | | {full} |")
            continue
        lines.append(
            f"| {key} | {e['mutants']} | {e['killed']} | {e['timeout']} | {e['survived']} | "
            f"{e['no_tests']} | {e['equivalent']} | {_fmt_rate(e)} | "
            f"{_fmt_rate(b)} | {e['seconds']:.0f} | {full} |"
        )
    for key in MODULES:
        e = mods.get(key)
        if e is None:
            continue
        eq = equivalent.get(key, {})
        lines += ["", f"## {key}", "", f"Files: {', '.join(MODULES[key].paths)}.", ""]
        if e["stale_equivalent"]:
            lines.append(
                "Stale entries of equivalent.toml (killed, or no longer generated): "
                + ", ".join(f"`{n}`" for n in e["stale_equivalent"])
            )
            lines.append("")
        listed = [(n, d) for n, d in e["not_killed"].items() if n in eq]
        open_ = [(n, d) for n, d in e["not_killed"].items() if n not in eq]
        lines.append(f"Equivalent ({len(listed)}):" if listed else "Equivalent: none.")
        for name, d in listed:
            lines += ["", f"- `{name}` ({d['status']}): {eq[name]}", "", "  ```diff"]
            lines += [f"  {line}" for line in d["diff"].splitlines()] + ["  ```"]
        lines += [
            "",
            f"Not killed and not argued equivalent ({len(open_)})" + (":" if open_ else "."),
        ]
        for name, d in open_:
            lines += ["", f"- `{name}` ({d['status']})", "", "  ```diff"]
            lines += [f"  {line}" for line in d["diff"].splitlines()] + ["  ```"]
    (OUT / "report.md").write_text("\n".join(lines) + "\n", encoding="utf-8")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--modules", default="all", help="all, or keys of MODULES, comma-separated")
    parser.add_argument("--jobs", type=int, default=2, help="mutmut --max-children (default 2)")
    parser.add_argument(
        "--label",
        choices=["after", "before"],
        default="after",
        help="before: write before.json (rates before tests/test_mutants_*.py), not results.json",
    )
    parser.add_argument(
        "--fresh",
        action="store_true",
        help="delete mutants/<module>/ first (default: reuse it; mutmut re-tests what changed)",
    )
    parser.add_argument(
        "--report-only", action="store_true", help="rewrite report.md from the JSON files"
    )
    args = parser.parse_args(argv)
    keys = list(MODULES) if args.modules == "all" else args.modules.split(",")
    unknown = [k for k in keys if k not in MODULES]
    if unknown:
        parser.error(f"--modules: unknown {unknown}; choose from all, {', '.join(MODULES)}")
    if args.jobs < 1:
        parser.error(f"--jobs must be >= 1, got {args.jobs}")
    OUT.mkdir(parents=True, exist_ok=True)
    target = OUT / ("before.json" if args.label == "before" else "results.json")
    results = json.loads(target.read_text()) if target.exists() else {"modules": {}}
    if not args.report_only:
        import mutmut

        results.update(
            mutmut=mutmut.__version__ if hasattr(mutmut, "__version__") else "?",
            python=sys.version.split()[0],
            jobs=args.jobs,
            order=list(MODULES),
        )
        equivalent = load_equivalent()
        for key in keys:
            print(f"[{key}] preparing mutants/{key}/", flush=True)
            work = prepare(key, MODULES[key], args.fresh)
            seconds = run_mutmut(key, work, args.jobs)
            entry = collect(key, work, equivalent.get(key, {}))
            entry["seconds"] = seconds
            # another run (of other modules) may have written the file since this one read it:
            # merge into what is there now, so neither run's entries are lost
            latest = json.loads(target.read_text())["modules"] if target.exists() else {}
            results["modules"] = {**latest, key: entry}
            results["total_seconds"] = sum(e["seconds"] for e in results["modules"].values())
            target.write_text(json.dumps(results, indent=1, sort_keys=True) + "\n")
            print(
                f"[{key}] {entry['mutants']} mutants, {entry['killed']} killed, "
                f"{entry['timeout']} timeout, {entry['survived']} survived, "
                f"{entry['no_tests']} no tests, {entry['equivalent']} equivalent: "
                f"kill rate {100 * entry['kill_rate']:.1f}% ({seconds:.0f} s)",
                flush=True,
            )
    if args.report_only:  # equivalent.toml may have changed since the run
        equivalent = load_equivalent()
        for key, entry in results["modules"].items():
            apply_equivalent(entry, equivalent.get(key, {}))
        target.write_text(json.dumps(results, indent=1, sort_keys=True) + "\n")
    after_path = OUT / "results.json"
    after = json.loads(after_path.read_text()) if after_path.exists() else {}
    before_path = OUT / "before.json"
    before = json.loads(before_path.read_text())["modules"] if before_path.exists() else {}
    write_report(after or {"modules": {}}, before)
    print(f"wrote {target.relative_to(ROOT)} and {(OUT / 'report.md').relative_to(ROOT)}")


if __name__ == "__main__":
    main()
