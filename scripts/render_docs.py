"""Render the numbers of the docs pages and README.md from the committed results files.

Every figure a page quotes from a benchmark or a reproduction lives in a marked region whose
text this script writes from ``benchmarks/results/``; nothing in such a region is typed by hand.
A region is a block (the opening comment alone on its line) or inline (inside a sentence)::

    <!-- results:four_room.table1 -->

    | Algorithm | ... (written by this script) |

    <!-- /results -->

    Table 1 took <!-- results:timing.wall four_room -->75 s<!-- /results --> of wall time.

The word after ``results:`` names a renderer of :data:`RENDERERS` (one function per table,
reading its results files); the words after it are the renderer's arguments. Markers inside
fenced code blocks are text, not regions.

    python scripts/render_docs.py            # rewrite every region of every page
    python scripts/render_docs.py --check    # exit 1 and name the regions that differ
    python scripts/render_docs.py --list     # the renderers, their arguments and files

A new results file gets a table by adding one function decorated with :func:`renderer`.
The pages are ``docs/**/*.md`` and ``README.md``; the output is byte-identical on re-run.
"""

from __future__ import annotations

import argparse
import difflib
import json
import re
import sys
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"

_OPEN = re.compile(r"<!-- results:(?P<spec>[^>]*?) -->")
_CLOSE = "<!-- /results -->"
_FENCE = re.compile(r"^ {0,3}(`{3,}|~{3,})", re.M)


class RenderError(Exception):
    """A page or a results file that cannot be rendered: the message names the place."""


# --- the registry --------------------------------------------------------------------------------
@dataclass(frozen=True)
class Renderer:
    """One table or value: ``render(*loaded_files, *args) -> markdown``.

    ``files`` are paths under the results folder; ``{0}``, ``{1}``, ... in them are the
    marker's arguments (``timing.wall four_room`` reads ``four_room/timing.json``).
    """

    name: str
    files: tuple[str, ...]
    render: Callable[..., str]
    inline: bool
    args: tuple[str, ...]
    doc: str


RENDERERS: dict[str, Renderer] = {}


def renderer(
    name: str, *files: str, inline: bool = False, args: Sequence[str] = ()
) -> Callable[[Callable[..., str]], Callable[..., str]]:
    """Register ``fn`` as the renderer ``name`` of the results ``files`` (see :class:`Renderer`)."""

    def register(fn: Callable[..., str]) -> Callable[..., str]:
        if name in RENDERERS:
            raise ValueError(f"renderer {name!r} registered twice")
        doc = (fn.__doc__ or "").strip().splitlines()
        RENDERERS[name] = Renderer(name, files, fn, inline, tuple(args), doc[0] if doc else "")
        return fn

    return register


def _load(path: Path) -> Any:
    if not path.is_file():
        raise RenderError(f"results file {path} not found")
    stat = path.stat()
    return _parse(path, stat.st_mtime_ns, stat.st_size)


@cache
def _parse(path: Path, mtime_ns: int, size: int) -> Any:
    """The file's content (JSON parsed), cached while the file is unchanged."""
    if path.suffix == ".json":
        return json.loads(path.read_text())
    return path.read_text()


def render_spec(spec: str, results: Path = RESULTS) -> str:
    """The text of the region whose opening marker reads ``<!-- results:SPEC -->``."""
    name, *args = spec.split()
    if name not in RENDERERS:
        raise RenderError(f"unknown renderer {name!r}; known: {', '.join(sorted(RENDERERS))}")
    r = RENDERERS[name]
    if len(args) != len(r.args):
        want = " ".join(r.args) or "no arguments"
        raise RenderError(f"renderer {name!r} takes {want}, got {args}")
    try:
        files = [results / f.format(*args) for f in r.files]
    except IndexError as exc:  # pragma: no cover - a registry bug
        raise RenderError(f"renderer {name!r}: {exc}") from None
    try:
        return r.render(*(_load(f) for f in files), *args)
    except (KeyError, IndexError, TypeError, ValueError) as exc:
        where = ", ".join(str(f.relative_to(results)) for f in files)
        raise RenderError(f"renderer {name!r} on {where}: {type(exc).__name__}: {exc}") from None


# --- regions -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Region:
    """A marked region of a page: ``text[start:end]`` is its body (between the two markers)."""

    spec: str
    start: int
    end: int
    line: int
    block: bool


def _fenced_spans(text: str) -> list[tuple[int, int]]:
    spans: list[tuple[int, int]] = []
    opened: tuple[int, str] | None = None
    for m in _FENCE.finditer(text):
        fence = m.group(1)
        if opened is None:
            opened = (m.start(), fence)
        elif fence[0] == opened[1][0] and len(fence) >= len(opened[1]):
            spans.append((opened[0], m.end()))
            opened = None
    if opened is not None:
        spans.append((opened[0], len(text)))
    return spans


def find_regions(text: str, page: str = "<page>") -> list[Region]:
    """The marked regions of ``text``, in order; a malformed one is a :class:`RenderError`."""
    fences = _fenced_spans(text)

    def fenced(i: int) -> bool:
        return any(a <= i < b for a, b in fences)

    regions: list[Region] = []
    pos = 0
    while True:
        m = _OPEN.search(text, pos)
        close = text.find(_CLOSE, pos)
        while close != -1 and fenced(close):
            close = text.find(_CLOSE, close + 1)
        while m is not None and fenced(m.start()):
            m = _OPEN.search(text, m.end())
        if m is None:
            if close != -1:
                line = text.count("\n", 0, close) + 1
                raise RenderError(f"{page}:{line}: {_CLOSE} without an opening marker")
            return regions
        line = text.count("\n", 0, m.start()) + 1
        if close != -1 and close < m.start():
            raise RenderError(
                f"{page}:{text.count(chr(10), 0, close) + 1}: {_CLOSE} without an opening marker"
            )
        if close == -1:
            raise RenderError(f"{page}:{line}: region {m.group('spec')!r} has no {_CLOSE}")
        nxt = _OPEN.search(text, m.end())
        if nxt is not None and nxt.start() < close and not fenced(nxt.start()):
            raise RenderError(
                f"{page}:{line}: region {m.group('spec')!r} has no {_CLOSE} before the next region"
            )
        block = text.startswith("\n", m.end())
        if block and not text[:close].endswith("\n"):
            raise RenderError(
                f"{page}:{line}: the {_CLOSE} of block region "
                f"{m.group('spec')!r} must start its own line"
            )
        regions.append(Region(m.group("spec").strip(), m.end(), close, line, block))
        pos = close + len(_CLOSE)


def _body(region: Region, rendered: str, page: str) -> str:
    if region.block:
        return "\n\n" + rendered.strip("\n") + "\n\n"
    if "\n" in rendered.strip("\n"):
        raise RenderError(
            f"{page}:{region.line}: renderer {region.spec!r} writes a block; "
            "put its opening marker alone on a line"
        )
    return rendered.strip("\n")


def render_text(text: str, page: str = "<page>", results: Path = RESULTS) -> str:
    """``text`` with every region rewritten from the results files."""
    out = []
    pos = 0
    for region in find_regions(text, page):
        try:
            rendered = render_spec(region.spec, results)
        except RenderError as exc:
            raise RenderError(f"{page}:{region.line}: {exc}") from None
        out += [text[pos : region.start], _body(region, rendered, page)]
        pos = region.end
    out.append(text[pos:])
    return "".join(out)


@dataclass(frozen=True)
class Mismatch:
    """A region whose committed text differs from what its results render."""

    page: str
    line: int
    spec: str
    diff: str

    def __str__(self) -> str:
        return (
            f"{self.page}:{self.line}: region {self.spec!r} differs from its results\n{self.diff}"
        )


def check_text(text: str, page: str = "<page>", results: Path = RESULTS) -> list[Mismatch]:
    """The regions of ``text`` that disagree with their results files."""
    bad = []
    for region in find_regions(text, page):
        try:
            rendered = render_spec(region.spec, results)
        except RenderError as exc:
            raise RenderError(f"{page}:{region.line}: {exc}") from None
        want = _body(region, rendered, page)
        have = text[region.start : region.end]
        if want != have:
            diff = "".join(
                difflib.unified_diff(
                    have.splitlines(keepends=True),
                    want.splitlines(keepends=True),
                    "committed",
                    "rendered",
                    n=0,
                )
            )
            bad.append(Mismatch(page, region.line, region.spec, diff))
    return bad


def pages(root: Path = ROOT) -> list[Path]:
    """The pages whose regions are rendered: ``docs/**/*.md`` and ``README.md``."""
    found = sorted((root / "docs").rglob("*.md"))
    readme = root / "README.md"
    return found + ([readme] if readme.is_file() else [])


# --- formatting helpers --------------------------------------------------------------------------
def _ci(value: float, ci: Sequence[float], fmt: str) -> str:
    return f"{value:{fmt}} [{ci[0]:{fmt}}, {ci[1]:{fmt}}]"


def _e4(x: float) -> str:
    return f"{x / 1e4:.3f}e4"


def _stat(st: dict[str, Any], fmt: str) -> str:
    """``mean [lo, hi]`` of a ``{"mean", "ci95"}`` statistic."""
    return _ci(st["mean"], st["ci95"], fmt)


def _sci(x: float) -> str:
    """``1.85e7``: three significant digits, the exponent without sign or padding."""
    mantissa, exponent = f"{x:.2e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def _seconds(s: float) -> str:
    return f"{s:,.0f} s" if s >= 100 else f"{s:.1f} s" if s >= 1 else f"{s:.2f} s"


def _lookup(data: Any, key: str) -> Any:
    """``data`` indexed by a dotted path (``summary.ratios.smile.mean_ci.0``)."""
    for part in key.split("."):
        if isinstance(data, list):
            data = data[int(part)]
        elif isinstance(data, dict):
            if part not in data:
                raise KeyError(f"{part!r} (of {key!r}; there: {', '.join(map(str, data))})")
            data = data[part]
        else:
            raise KeyError(f"{part!r} of {key!r}: {type(data).__name__} has no keys")
    return data


def _table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


# --- generic renderers ---------------------------------------------------------------------------
@renderer("value", "{0}", inline=True, args=("FILE", "KEY", "FORMAT"))
def value(data: Any, file: str, key: str, fmt: str) -> str:
    """One number of a JSON results file: ``value four_room/timing.json wall_s .1f``."""
    v = _lookup(data, key)
    if not isinstance(v, (int, float)) or isinstance(v, bool):
        raise TypeError(f"{key!r} is {v!r}, not a number")
    return f"{v:{fmt}}"


@renderer("code", "{0}", inline=True, args=("FILE", "KEY"))
def code(data: Any, file: str, key: str) -> str:
    """One string of a JSON results file as code (a command, a date): ``code FILE meta.command``."""
    v = _lookup(data, key)
    if not isinstance(v, str):
        raise TypeError(f"{key!r} is {v!r}, not a string")
    return f"`{v}`"


@renderer("ci", "{0}", inline=True, args=("FILE", "KEY", "FORMAT"))
def ci(data: Any, file: str, key: str, fmt: str) -> str:
    """``value [lo, hi]``: KEY a ``{mean, ci95}`` statistic, or a number with a KEY_ci sibling."""
    v = _lookup(data, key)
    if isinstance(v, dict):
        return _stat(v, fmt)
    parent, _, last = key.rpartition(".")
    bounds = _lookup(data, f"{parent}.{last}_ci" if parent else f"{last}_ci")
    return _ci(v, bounds, fmt)


@renderer("timing.wall", "{0}/timing.json", inline=True, args=("RUN",))
def timing_wall(timing: dict[str, Any], run: str) -> str:
    """A run's wall time (``timing.json``): ``75 s``."""
    return _seconds(timing["wall_s"] if "wall_s" in timing else timing["wall_seconds"])


@renderer("timing.parts", "{0}/timing.json", inline=True, args=("RUN",))
def timing_parts(timing: dict[str, Any], run: str) -> str:
    """A run's wall time and its parts: ``75 s wall (development 67 s, tasks 5.1 s)``."""
    if "wall_seconds" in timing:  # playworld: per-run CPU seconds of each stage
        per = timing["per_run"]
        parts = {k: sum(r[k] for r in per) for k in per[0]}
        text = ", ".join(f"{k.replace('_', ' ')} {_seconds(v)}" for k, v in parts.items())
        return (
            f"{_seconds(timing['wall_seconds'])} wall with {timing['jobs']} jobs "
            f"({text}, summed over the {len(per)} seeds)"
        )
    parts = {
        k[:-2]: v
        for k, v in timing.items()
        if k.endswith("_s") and not k.endswith("_per_s") and k != "wall_s"
    }
    text = ", ".join(f"{k.replace('_', ' ')} {_seconds(v)}" for k, v in parts.items())
    rate = timing.get("task_primitive_steps_per_s")
    if rate is not None:
        text += f"; the tasks at {_sci(rate)} primitive steps/s"
    return f"{_seconds(timing['wall_s'])} wall with {timing['jobs']} jobs ({text})"


@renderer("text", "{0}", args=("FILE",))
def text_file(text: str, file: str) -> str:
    """A committed text report, verbatim, in a code block."""
    return "```text\n" + text.rstrip("\n") + "\n```\n"


# --- Four-Room, Table 1 --------------------------------------------------------------------------
_FOUR_ROOM_METHODS = {
    "q_learning": "Q-Learning",
    "random": "Random (options to random goals)",
    "smile": "SMILe",
}


@renderer("four_room.table1", "four_room/results.json", "four_room_paper_literal/results.json")
def four_room_table1(rec: dict[str, Any], lit: dict[str, Any]) -> str:
    """Table 1: the recommended learner with CIs, the paper-literal one, the paper's figures."""
    rows = []
    for m, label in _FOUR_ROOM_METHODS.items():
        r, p = rec["summary"]["methods"][m], lit["summary"]["methods"][m]
        rows.append(
            [
                label,
                f"{_e4(r['mean'])} [{_e4(r['mean_ci'][0])}, {_e4(r['mean_ci'][1])}]",
                f"{_e4(r['max'])} [{_e4(r['max_ci'][0])}, {_e4(r['max_ci'][1])}]",
                _e4(p["mean"]),
                _e4(p["max"]),
                _e4(r["paper_mean"]),
                _e4(r["paper_max"]),
            ]
        )
    for m in ("smile", "random"):
        r, p = rec["summary"]["ratios"][m], lit["summary"]["ratios"][m]
        bold = "**" if m == "smile" else ""
        rows.append(
            [
                f"{_FOUR_ROOM_METHODS[m].split(' ')[0]} / Q-learning",
                f"{bold}{r['mean']:.3f}{bold} [{r['mean_ci'][0]:.3f}, {r['mean_ci'][1]:.3f}]",
                f"{bold}{r['max']:.3f}{bold} [{r['max_ci'][0]:.3f}, {r['max_ci'][1]:.3f}]",
                _ci(p["mean"], p["mean_ci"], ".2f"),
                _ci(p["max"], p["max_ci"], ".2f"),
                f"{r['paper_mean']:.3f}",
                f"{r['paper_max']:.3f}",
            ]
        )
    header = [
        "Algorithm",
        "Mean, recommended",
        "Max, recommended",
        "Mean, paper-literal",
        "Max, paper-literal",
        "Mean (paper)",
        "Max (paper)",
    ]
    return _table(header, rows)


@renderer("four_room.wins", "four_room/results.json", "four_room_paper_literal/results.json")
def four_room_wins(rec: dict[str, Any], lit: dict[str, Any]) -> str:
    """Table 1's goals where the options beat Q-learning, both learners."""
    rows = []
    for m in ("smile", "random"):
        rows.append(
            [
                f"{_FOUR_ROOM_METHODS[m]} / Q-learning",
                f"{100 * rec['summary']['ratios'][m]['per_goal_win_rate']:.1f}%",
                f"{100 * lit['summary']['ratios'][m]['per_goal_win_rate']:.1f}%",
            ]
        )
    return _table(["options", "goals where better, recommended", "paper-literal"], rows)


def _verdict(ratio: dict[str, Any], stat: str, below: bool) -> str:
    """Does ``ratio < 1`` (``below``) or ``ratio > 1`` hold, by its 95% CI over seeds?"""
    v, (lo, hi) = ratio[stat], ratio[f"{stat}_ci"]
    holds, fails = (hi < 1, lo > 1) if below else (lo > 1, hi < 1)
    word = "**holds**" if holds else "does not hold" if fails else "not resolved (CI spans 1)"
    return f"{word}: {v:.2f} [{lo:.2f}, {hi:.2f}]"


@renderer("four_room.claims", "four_room/results.json", "four_room_paper_literal/results.json")
def four_room_claims(rec: dict[str, Any], lit: dict[str, Any]) -> str:
    """The paper's two orderings of Table 1, judged by the ratios' 95% CIs, both learners."""
    claims = (
        ("SMILe below Q-learning (SMILe/Q < 1)", "smile", True),
        ("Q-learning below Random (Random/Q > 1)", "random", False),
    )
    rows = []
    for text, m, below in claims:
        cells = [text]
        for res in (rec, lit):
            cells += [_verdict(res["summary"]["ratios"][m], s, below) for s in ("mean", "max")]
        rows.append(cells)
    header = [
        "claim",
        "recommended, mean",
        "recommended, max",
        "paper-literal, mean",
        "paper-literal, max",
    ]
    return _table(header, rows)


@renderer("four_room.diffusion", "four_room/results.json")
def four_room_diffusion(res: dict[str, Any]) -> str:
    """Diffusion time of each option set (exact, random policy): mean [min, max] over seeds."""
    rows = []
    for m, label in _FOUR_ROOM_METHODS.items():
        cells = [label]
        for kind in ("primitive", "decisions"):
            xs = res["diffusion_time"][m][kind]
            cells.append(f"{sum(xs) / len(xs):.4g} [{min(xs):.4g}, {max(xs):.4g}]")
        rows.append(cells)
    return _table(["Option set", "primitive steps", "decisions"], rows)


# --- the sweep -----------------------------------------------------------------------------------
_MAP_LABELS = {"10x10": "10x10 (the paper's size)"}


@renderer("sweep.evaluation", "sweep/results.json")
def sweep_evaluation(res: dict[str, Any]) -> str:
    """The chosen configuration on the evaluation set, criterion map first."""
    chosen = res["selection"]["chosen"][0]
    evaluation = res["evaluation"]["configurations"][chosen]
    first = res["config"]["criterion_map"]
    maps = [first] + [m for m in res["config"]["maps"].split(",") if m != first]
    rows = []
    for i, m in enumerate(maps):
        s = evaluation[m]["summary"]
        cells = [_MAP_LABELS.get(m, m)]
        for method in ("smile", "random"):
            r = s[method]
            cells += [
                _ci(r["ratio_mean"], r["ratio_mean_ci"], ".3f"),
                _ci(r["ratio_max"], r["ratio_max_ci"], ".3f"),
            ]
        cells.append(f"{100 * s['smile']['win_rate']:.1f}%" + (" of goals" if i == 0 else ""))
        rows.append(cells)
    header = ["map", "SMILe/Q mean", "SMILe/Q max", "Random/Q mean", "Random/Q max", "SMILe wins"]
    return _table(header, rows)


@renderer("sweep.chosen", "sweep/results.json", inline=True)
def sweep_chosen(res: dict[str, Any]) -> str:
    """The configuration the sweep chose on its selection set, as code."""
    return f"`{res['selection']['chosen'][0]}`"


@renderer("sweep.size", "sweep/results.json", inline=True)
def sweep_size(res: dict[str, Any]) -> str:
    """How many configurations, maps, goals and seeds the sweep ran."""
    c = res["config"]
    return (
        f"{len(res['configurations'])} configurations on {len(c['maps'].split(','))} maps, "
        f"{c['goals']:,} goals x {c['seeds']} development seeds"
    )


@renderer("sweep.learner_range", "sweep/results.json", inline=True, args=("LEARNER",))
def sweep_learner_range(res: dict[str, Any], learner: str) -> str:
    """SMILe/Q mean of every selection-set configuration with one task learner: ``2.24 to 6.85``."""
    configs = res["selection"]["configurations"]
    ratios = [
        maps[m]["summary"]["smile"]["ratio_mean"]
        for name, maps in configs.items()
        if name.split("|")[0] == learner
        for m in maps
    ]
    if not ratios:
        raise ValueError(f"no configuration with the task learner {learner!r}")
    return f"{min(ratios):.2f} to {max(ratios):.2f}"


# --- subgoal rules head to head ------------------------------------------------------------------
_RULES = {
    "smile": "SMILe (Eq. 1-2)",
    "smile_betweenness": "SMILe x betweenness",
    "betweenness": "Betweenness",
    "eigenoptions": "Eigenoptions",
    "covering": "Covering options",
    "random": "Random subgoals",
    "hallways": "Hallways (oracle)",
}


@renderer("compare.table", "compare/results.json")
def compare_table(res: dict[str, Any]) -> str:
    """Every rule's ratio to Q-learning per map and learner, and the Playworld's Q/rule."""
    return _compare(res)


@renderer("compare.rules", "{0}/results.json", args=("RUN",))
def compare_rules(res: dict[str, Any], run: str) -> str:
    """``compare.table`` of another compare run (e.g. ``minigrid/compare``): a rule skipped on
    a map says so; no Playworld column when the run had no Playworld part."""
    return _compare(res)


def _compare(res: dict[str, Any]) -> str:
    maps = res["config"]["maps"].split(",")
    learners = res["config"]["learners"].split(",")
    with_playworld = bool(res["playworld"])
    rows = []
    for rule in res["config"]["rules"].split(","):
        cells = [_RULES.get(rule, rule)]
        for m in maps:
            for learner in learners:
                r = res["four_room"][m][learner]["summary"].get(rule)
                if r is None:  # a rule that cannot read the map (results.json's skipped_rules)
                    cells.append("skipped")
                    continue
                cells.append(
                    f"{_ci(r['ratio_mean'], r['ratio_mean_ci'], '.2f')} / "
                    f"{r['ratio_max']:.2f} ({100 * r['win_rate']:.0f}%)"
                )
        if with_playworld:
            pw = [res["playworld"][learner].get(rule) for learner in learners]
            if any(p is None for p in pw):
                cells.append("(Four-Room only)")
            else:
                cells.append(" / ".join(_stat(p["final_ratio_q_over_smile"], ".2f") for p in pw))
        rows.append(cells)
    header = ["subgoals"] + [f"{m} {learner}" for m in maps for learner in learners]
    header[1] += ": mean / max ratio (wins)"
    if with_playworld:
        header.append(f"Playworld Q/rule ({' / '.join(learners)})")
    return _table(header, rows)


# --- Playworld -----------------------------------------------------------------------------------
@renderer("playworld.summary", "playworld/results.json", "playworld_paper_literal/results.json")
def playworld_summary(rec: dict[str, Any], lit: dict[str, Any]) -> str:
    """Self-development and stage two against the paper's figures, both learners."""
    paper = rec["paper"]
    ra, la = rec["aggregate"], lit["aggregate"]

    def cross(a: dict[str, Any], per: list[Any]) -> str:
        c = a["crossover_episode"]
        return f"{c['seeds_with_crossover']}/{len(per)} seeds"

    rows = [
        [
            "self-development episodes",
            f"about {paper['development_episodes']:,}",
            _stat(ra["development_episodes"], ",.0f"),
            _stat(la["development_episodes"], ",.0f"),
        ],
        [
            "self-development primitive steps",
            f"about {paper['development_steps']:,}",
            _stat(ra["development_steps"], ",.0f"),
            _stat(la["development_steps"], ",.0f"),
        ],
        [
            "skills",
            f"{paper['n_skills']}",
            _stat(ra["n_skills"], ".1f"),
            _stat(la["n_skills"], ".1f"),
        ],
        [
            "SMILe total (stage one included) below Q-learning's",
            paper["crossover"],
            cross(ra, rec["per_seed"]),
            cross(la, lit["per_seed"]),
        ],
        [
            "Q-learning total / SMILe total at the end",
            paper["final_ratio_q_over_smile"],
            _stat(ra["final_ratio_q_over_smile"], ".2f"),
            _stat(la["final_ratio_q_over_smile"], ".2f"),
        ],
        ["Q-learning total steps", "-", _stat(ra["q_total"], ",.0f"), _stat(la["q_total"], ",.0f")],
        [
            "SMILe total steps (stage one + two)",
            "-",
            _stat(ra["smile_total"], ",.0f"),
            _stat(la["smile_total"], ",.0f"),
        ],
        [
            "SMILe stage-two steps",
            "-",
            _stat(ra["smile_stage_two_total"], ",.0f"),
            _stat(la["smile_stage_two_total"], ",.0f"),
        ],
    ]
    return _table(["quantity", "paper", "recommended", "paper-literal"], rows)


@renderer("playworld.tasks", "playworld/results.json", "playworld_paper_literal/results.json")
def playworld_tasks(rec: dict[str, Any], lit: dict[str, Any]) -> str:
    """Stage two per task: primitive steps of Q-learning and of SMILe, both learners."""
    rows = []
    for task in rec["config"]["tasks"]:
        r, p = rec["aggregate"]["tasks"][str(task)], lit["aggregate"]["tasks"][str(task)]
        rows.append(
            [
                str(task),
                _stat(r["q_learning"]["steps"], ",.0f"),
                _stat(r["smile"]["steps"], ",.0f"),
                _stat(p["q_learning"]["steps"], ",.0f"),
                _stat(p["smile"]["steps"], ",.0f"),
            ]
        )
    header = [
        "task",
        "Q-learning, recommended",
        "SMILe, recommended",
        "Q-learning, paper-literal",
        "SMILe, paper-literal",
    ]
    return _table(header, rows)


# --- MiniGrid ------------------------------------------------------------------------------------
def _triple(x: Sequence[float], fmt: str) -> str:
    """``mean [lo, hi]`` of a ``[mean, lo, hi]`` list (bench_minigrid's format)."""
    return _ci(x[0], x[1:], fmt)


@renderer("minigrid.speed", "minigrid/results.json")
def minigrid_speed(res: dict[str, Any]) -> str:
    """The adapter's step rate against MiniGrid's own (median of interleaved rounds)."""
    sp = res["speed"]["median_steps_per_s"]
    rows = [
        ["MiniGrid (`gym.make`, image built every step)", f"{sp['minigrid']:,.0f}"],
        ["MiniGridState, image built (`skip_obs=False`)", f"{sp['adapter_with_image']:,.0f}"],
        ["MiniGridState (default: image skipped)", f"{sp['adapter']:,.0f}"],
    ]
    return _table(["variant", "primitive steps/s"], rows)


@renderer("minigrid.fourrooms", "minigrid/results.json")
def minigrid_fourrooms(res: dict[str, Any]) -> str:
    """FourRooms goals: steps of Q-learning, random subgoals and SMILe, and the ratios."""
    s = res["fourrooms"]["summary"]
    labels = {"q_learning": "Q-Learning", "random": "Random subgoals", "smile": "SMILe"}
    rows = [
        [labels[m], _triple(s[m]["mean_steps"], ",.0f"), _triple(s[m]["max_steps"], ",.0f"), ""]
        for m in labels
    ]
    for key, label in (
        ("smile_over_q", "SMILe / Q-Learning"),
        ("random_over_q", "Random subgoals / Q-Learning"),
        ("smile_over_random", "SMILe / Random subgoals"),
    ):
        if key not in s:  # results of an older bench
            continue
        r = s[key]
        rows.append(
            [
                label,
                _triple(r["mean"], ".3f"),
                _triple(r["max"], ".3f"),
                f"{100 * r['goals_better']:.0f}%",
            ]
        )
    return _table(["method", "mean", "max", "goals where better"], rows)


@renderer("minigrid.engines", "minigrid/results.json")
def minigrid_engines(res: dict[str, Any]) -> str:
    """FourRooms tasks on both engines with the same options: steps and the paired ratio."""
    ec = res["engine_check"]
    labels = {"q_learning": "Q-Learning", "random": "Random subgoals", "smile": "SMILe"}
    rows = [
        [
            labels[m],
            _triple(ec["per_method"][m]["compiled_mean_steps"], ",.0f"),
            _triple(ec["per_method"][m]["python_mean_steps"], ",.0f"),
            _triple(ec["per_method"][m]["compiled_over_python"], ".3f"),
        ]
        for m in labels
    ]
    for key, label in (("smile_over_q", "SMILe / Q-Learning"),
                       ("smile_over_random", "SMILe / Random subgoals")):  # fmt: skip
        c, p = ec["summary"]["compiled"][key]["mean"], ec["summary"]["python"][key]["mean"]
        rows.append([f"{label} (mean)", _triple(c, ".3f"), _triple(p, ".3f"), ""])
    return _table(["method", "compiled", "python", "compiled / python"], rows)


@renderer("minigrid.events", "minigrid/results.json")
def minigrid_events(res: dict[str, Any]) -> str:
    """DoorKey and Unlock: how many seeds' skills reach the key and the door."""
    rows = []
    for part in ("events", "events_all"):
        for world, s in res[part]["summary"].items():
            rows.append(
                [
                    world,
                    res[part]["actions"],
                    str(s["seeds"]),
                    str(s["subgoal_holds_key"]),
                    str(s["subgoal_door_open"]),
                    str(s["option_from_start_picks_key"]),
                    str(s["option_from_start_opens_door"]),
                    _triple(s["develop_cpu_s"], ".1f"),
                ]
            )
    header = [
        "world",
        "actions",
        "seeds",
        "a subgoal holds the key",
        "a subgoal has the door open",
        "an option from the start picks up the key",
        "... opens the door",
        "develop CPU s",
    ]
    return _table(header, rows)


@renderer("minigrid.ratio", "minigrid/results.json", inline=True)
def minigrid_ratio(res: dict[str, Any]) -> str:
    """The adapter's speed-up over MiniGrid's own step: ``16.8x``."""
    return f"{res['speed']['adapter_over_minigrid']:.1f}x"


@renderer("mutation.table", "mutation/results.json", "mutation/before.json")
def mutation_table(after: dict[str, Any], before: dict[str, Any]) -> str:
    """Mutation testing (benchmarks/mutation.py): kill rate per module, before and after."""
    rows = []
    for key in after["order"]:
        a, b = after["modules"].get(key), before["modules"].get(key)
        rate_b = f"{100 * b['kill_rate']:.1f}%" if b else "not run"
        full = _seconds(b["seconds"]) if b else ""
        if a is None:
            rows.append([f"`{key}`", "not run", "", "", "", rate_b, "not run", "", full])
            continue
        rows.append(
            [
                f"`{key}`",
                str(a["mutants"]),
                str(a["killed"] + a["timeout"]),
                str(a["survived"] + a["no_tests"] + a["other"] - a["equivalent"]),
                str(a["equivalent"]),
                rate_b,
                f"{100 * a['kill_rate']:.1f}%",
                _seconds(a["seconds"]),
                full,
            ]
        )
    header = ["module", "mutants", "killed", "not killed", "equivalent", "before", "after"]
    header += ["re-run", "full run"]
    return _table(header, rows)


# --- SB3 hard-exploration benchmark (issue 23) ---------------------------------------------------
SETS_OF_MAPS = ("selection", "evaluation")

_SB3_WORLDS = {
    "four_room": "Four-Room 13x13",
    "nine_room": "nine rooms 22x22",
    "minigrid": "MiniGrid FourRooms",
}


@renderer("sb3.table", "sb3/results.json")
def sb3_table(res: dict[str, Any]) -> str:
    """bench_sb3.py: primitive steps to 90% greedy success, mean [95% CI], per world and method."""
    rows = []
    for world, ws in res["summary"].items():
        pairs = {p["options"]: p for p in ws["pairs"]}
        cost = (ws.get("development") or {}).get("development_primitive_steps")
        for method, m in ws["methods"].items():
            p = pairs.get(method)
            ratio = f"{p['ratio']:.2f}x {p['plain']}" if p else ""
            pay = ""
            if p:
                pay = f"{p['tasks_to_pay_off']:,.0f}" if p["tasks_to_pay_off"] else "never"
            rows.append(
                [
                    _SB3_WORLDS.get(world, world),
                    method,
                    f"{m['reached']}/{m['n']}",
                    f"{m['mean']:,.0f} [{m['ci'][0]:,.0f}, {m['ci'][1]:,.0f}]",
                    ratio,
                    f"{cost:,}" if p and cost else "",
                    pay,
                ]
            )
    header = [
        "World",
        "Method",
        "reached",
        "primitive steps to 90% [95% CI]",
        "vs plain twin",
        "skills' cost",
        "tasks to pay off",
    ]
    return _table(header, rows)


@renderer("sb3.pairs", "sb3/results.json")
def sb3_pairs(res: dict[str, Any]) -> str:
    """bench_sb3.py, the README's view: each option method over its plain twin, per world."""
    names = {"smdp_dqn": "SMDPDQN / DQN", "smdp_ppo": "SMDPPPO / PPO"}
    rows = []
    for world, ws in res["summary"].items():
        for p in ws["pairs"]:
            if p["options"] not in names:  # MaskablePPO, for comparison: on the docs' page
                continue
            a, b = ws["methods"][p["options"]], ws["methods"][p["plain"]]
            ci = p.get("ratio_ci")
            cell = f"**{p['ratio']:.2f}**" + (f" [{ci[0]:.2f}, {ci[1]:.2f}]" if ci else "")
            rows.append(
                [
                    _SB3_WORLDS.get(world, world),
                    names.get(p["options"], p["options"]),
                    cell,
                    f"{a['reached']}/{a['n']} vs {b['reached']}/{b['n']}",
                    f"{a['mean']:,.0f} vs {b['mean']:,.0f}",
                ]
            )
    header = ["World", "Pair", "steps ratio [95% CI]", "runs that reached 90%", "mean steps"]
    return _table(header, rows)


def _gen_families(res: dict[str, Any], sets: Sequence[str]) -> str:
    rules = res["config"]["rules"].split(",")
    rows = []
    for family, per_set in res["families"].items():
        for name in sets:
            per_rule = per_set[name]
            cells = [family, name, str(per_rule[rules[0]]["maps"])]
            for rule in rules:
                a = per_rule[rule]
                cells.append(
                    f"{_ci(a['ratio_mean'], a['ratio_mean_ci'], '.2f')} "
                    f"({_ci(a['ratio_max'], a['ratio_max_ci'], '.2f')})"
                )
            rows.append(cells)
    header = ["family", "map seeds", "maps", *(f"{_RULES.get(r, r)} / Q mean (max)" for r in rules)]
    return _table(header, rows)


@renderer("generalize.families", "{0}/results.json", args=("RUN",))
def generalize_families(res: dict[str, Any], run: str) -> str:
    """A generalization run (``RUN``, e.g. ``generalize``): per family and set, each rule / Q."""
    return _gen_families(res, SETS_OF_MAPS)


@renderer("generalize.goals", "{0}/results.json", args=("RUN",))
def generalize_goals(res: dict[str, Any], run: str) -> str:
    """Issue 21's goals on the evaluation maps, per family: holds / does not hold."""
    names = {
        "mean": "SMILe/Q mean <= 0.75",
        "max": "SMILe/Q max <= 0.9 (CI upper end < 1)",
        "vs_betweenness": "SMILe <= betweenness (mean)",
        "vs_random": "SMILe < random subgoals (mean)",
    }
    by_rule = {"smile": res["verdicts"], **res.get("verdicts_by_rule", {})}
    if len(by_rule) == 1:
        rows = [[family, *(v.get(k, "—") for k in names)] for family, v in res["verdicts"].items()]
        return _table(["family", *names.values()], rows)
    rows = [
        [family, _RULES.get(rule, rule), *(v.get(k, "—") for k in names)]
        for family in res["verdicts"]
        for rule, per_family in by_rule.items()
        for v in (per_family[family],)
    ]
    return _table(["family", "SMILe's rule", *names.values()], rows)


@renderer("generalize.bill", "{0}/results.json", args=("RUN",))
def generalize_bill(res: dict[str, Any], run: str) -> str:
    """The development bill per family (evaluation maps): SMILe's development steps (those of
    its first variant, ``smile_*``, where the run has one), the steps saved per task against
    Q-learning, and the break-even number of tasks (median over maps)."""
    rule = _smile_variant(res)
    per: dict[str, list[dict[str, Any]]] = {}
    for rec in res["maps"]:
        if rec["set"] == "evaluation":
            per.setdefault(rec["family"], []).append(rec["rules"][rule])
    rows = []
    for family, recs in per.items():
        dev = [r["development_steps"] for r in recs]
        saved = [r["steps_saved_per_task"] for r in recs]
        n_paying, median = _median_break_even(r["break_even_tasks"] for r in recs)
        rows.append(
            [
                family,
                f"{sum(dev) / len(dev):,.0f}",
                f"{sum(saved) / len(saved):,.0f}",
                f"{n_paying} of {len(recs)}",
                median,
            ]
        )
    header = [
        "family",
        f"{_RULES.get(rule, rule)} development steps (mean)",
        "steps saved per task (mean)",
        "maps where its options save",
        "break-even tasks (median of those)",
    ]
    return _table(header, rows)


def _smile_variant(res: dict[str, Any]) -> str:
    """The run's first SMILe variant (the rules generalize judged in ``verdicts_by_rule``, see
    ``generalize.smile_variants``), else ``smile``."""
    return next(iter(res.get("verdicts_by_rule", {})), "smile")


def _median_break_even(values: Iterable[float | str]) -> tuple[int, str]:
    """Of break-even counts (``"never"`` where nothing is saved): how many pay off, and the
    median of those (``"never"`` if none does)."""
    paying = sorted(v for v in values if v != "never")
    return len(paying), f"{paying[len(paying) // 2]:,.0f}" if paying else "never"


@renderer("generalize.readme", "{0}/results.json", args=("RUN",))
def generalize_readme(res: dict[str, Any], run: str) -> str:
    """README: the evaluation maps of a generalization run, per family: each rule / Q mean
    [95% CI over maps] (max), and the break-even tasks of the first SMILe variant (median over
    the maps where it saves; ``smile`` where the run has no variant)."""
    rules = res["config"]["rules"].split(",")
    variant = _smile_variant(res)
    even: dict[str, list[float | str]] = {}
    for rec in res["maps"]:
        if rec["set"] == "evaluation":
            even.setdefault(rec["family"], []).append(rec["rules"][variant]["break_even_tasks"])
    rows = []
    for family, per_set in res["families"].items():
        per_rule = per_set["evaluation"]
        cells = [family, str(per_rule[rules[0]]["maps"])]
        for rule in rules:
            a = per_rule[rule]
            cells.append(
                f"{_ci(a['ratio_mean'], a['ratio_mean_ci'], '.2f')} ({a['ratio_max']:.2f})"
            )
        cells.append(_median_break_even(even.get(family, []))[1])
        rows.append(cells)
    header = ["family", "maps", *(f"{_RULES.get(r, r)}" for r in rules)]
    return _table([*header, f"{_RULES.get(variant, variant)}: break-even tasks"], rows)


def _budget(r: dict[str, Any]) -> dict[str, Any]:
    """A playworld_budget.py row's development budget (its ``chosen`` has the same keys)."""
    return {k: r[k] for k in ("babbling_episodes", "acquisition_episodes", "max_skills")}


@renderer("playworld.bill", "playworld_budget/results.json", "playworld/results.json")
def playworld_bill(res: dict[str, Any], pw: dict[str, Any]) -> str:
    """README: the Playworld's development bill on the evaluation seeds, today's budget and the
    one chosen on the selection seeds, against the paper's figures."""
    rows = []
    for r in res["evaluation"]:
        name = "chosen on the selection seeds" if _budget(r) == res["chosen"] else "the defaults"
        lo, hi = r["ratio_with_development_ci95"]
        rows.append(
            [
                f"{r['babbling_episodes']} / {r['acquisition_episodes']} ({name})",
                f"{r['development_steps']:,.0f}",
                f"{r['ratio_stage_two_only']:.2f}",
                f"**{r['ratio_with_development']:.2f}** [{lo:.2f}, {hi:.2f}]",
            ]
        )
    paper = pw["paper"]
    rows.append(
        [
            "the paper",
            f"about {paper['development_steps']:,}",
            "",
            paper["final_ratio_q_over_smile"],
        ]
    )
    header = ["babbling / acquisition episodes", "development steps", "Q / SMILe, tasks alone"]
    return _table([*header, "Q / SMILe, development counted [95% CI]"], rows)


@renderer("generalize.selection", "generalize_selection/results.json")
def generalize_selection(res: dict[str, Any]) -> str:
    """generalize_select.py: SMILe/Q per family on the selection maps, one row per variant."""
    families = list(next(iter(res["variants"].values()))["families"])
    rows = []
    for name, v in res["variants"].items():
        mark = " (chosen)" if name == res["chosen"] else ""
        cells = [
            f"{v['families'][f]['ratio_mean']:.3f} ({v['families'][f]['ratio_max']:.2f})"
            for f in families
        ]
        kw = json.dumps(v["kwargs"]) if v["kwargs"] else "—"
        flags = [f"--{k.replace('_', '-')} {x}" for k, x in v.get("flags", {}).items()]
        rule = ", ".join([v.get("rule", "smile"), *flags])
        rows.append([f"{name}{mark}", rule, f"`{kw}`", *cells, f"**{v['criterion']:.3f}**"])
    header = [
        "variant",
        "--rules (flags)",
        "--four-room-kwargs",
        *families,
        "criterion: mean over maps",
    ]
    return _table(header, rows)


@renderer("playworld.budget", "playworld_budget/results.json")
def playworld_budget(res: dict[str, Any]) -> str:
    """playworld_budget.py: the Playworld's development budgets, selection and evaluation seeds."""
    rows = []
    for name in ("selection", "evaluation"):
        for r in res[name]:
            mark = " (chosen)" if _budget(r) == res["chosen"] else ""
            lo, hi = r["ratio_with_development_ci95"]
            rows.append(
                [
                    f"{name} (base seed {r['base_seed']})",
                    f"{r['babbling_episodes']} / {r['acquisition_episodes']} / "
                    f"{r['max_skills']}{mark}",
                    f"{r['development_steps']:,.0f}",
                    f"{r['smile_stage_two_total']:,.0f}",
                    f"{r['q_total']:,.0f}",
                    f"**{r['ratio_with_development']:.2f}** [{lo:.2f}, {hi:.2f}]",
                    f"{r['ratio_stage_two_only']:.2f}",
                ]
            )
    header = ["seeds", "babbling / acquisition episodes / max skills", "development steps"]
    header += ["SMILe stage two", "Q-learning", "Q / SMILe, development counted [95% CI]"]
    header += ["Q / SMILe stage two alone"]
    return _table(header, rows)


@renderer("sb3.goals", "sb3/results.json")
def sb3_goals(res: dict[str, Any]) -> str:
    """bench_sb3.py: issue 23's goals, holds / does not hold, per world and pair."""
    names = {"smdp_dqn": "SMDPDQN", "smdp_ppo": "SMDPPPO", "dqn": "DQN", "ppo": "PPO"}
    rows = []
    for world, ws in res["summary"].items():
        for g in ws.get("goals", []):
            every = g.get("every_seed_reached")
            a = ws["methods"][g["options"]]
            rows.append(
                [
                    _SB3_WORLDS.get(world, world),
                    f"{names.get(g['options'], g['options'])} <= {g['target']}x "
                    f"{names.get(g['plain'], g['plain'])}",
                    f"{g['ratio']:.2f} [{g['ratio_ci'][0]:.2f}, {g['ratio_ci'][1]:.2f}]",
                    "**holds**" if g["holds"] else "does not hold",
                    ""
                    if every is None
                    else f"{a['reached']}/{a['n']}: " + ("**holds**" if every else "does not hold"),
                ]
            )
    header = ["World", "goal (CI's upper end below the twin's mean)", "ratio [95% CI]"]
    header += ["verdict", "every seed reached"]
    return _table(header, rows)


# --- command line --------------------------------------------------------------------------------
def _check_all(root: Path, results: Path) -> list[Mismatch]:
    bad: list[Mismatch] = []
    for page in pages(root):
        bad += check_text(page.read_text(), str(page.relative_to(root)), results)
    return bad


def main(argv: Sequence[str] | None = None) -> int:
    """Rewrite (or ``--check``) every page's regions; returns the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--check",
        action="store_true",
        help="change nothing; exit 1 if a region differs from its results",
    )
    parser.add_argument("--list", action="store_true", help="list the renderers")
    parser.add_argument("--root", type=Path, default=ROOT, help=argparse.SUPPRESS)
    parser.add_argument("--results", type=Path, default=RESULTS, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.list:
        for r in RENDERERS.values():
            spec = " ".join([r.name, *r.args])
            print(
                f"{spec:40} {'inline' if r.inline else 'block '} {', '.join(r.files)}\n"
                f"{'':40} {r.doc}"
            )
        return 0
    try:
        if args.check:
            bad = _check_all(args.root, args.results)
            for m in bad:
                print(m, file=sys.stderr)
            if bad:
                print(
                    f"{len(bad)} region(s) differ from benchmarks/results: run "
                    "`python scripts/render_docs.py`",
                    file=sys.stderr,
                )
            return 1 if bad else 0
        changed = 0
        for page in pages(args.root):
            text = page.read_text()
            new = render_text(text, str(page.relative_to(args.root)), args.results)
            if new != text:
                page.write_text(new)
                changed += 1
                print(f"rendered {page.relative_to(args.root)}")
        print(f"{changed} page(s) changed")
        return 0
    except RenderError as exc:
        print(f"render_docs: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
