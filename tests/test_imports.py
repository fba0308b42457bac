"""The package's imports run one way, down the floors of DESIGN.md, with no circle.

DESIGN.md ("Dependency direction"): cli -> experiments -> smile -> skills -> wrappers / tabular /
smdp_dqn -> options -> spaces / model / interest. The modules it does not name sit here:
``train``, ``zoo`` and ``_cli_common`` beside the experiments (sub-commands of the CLI), the
package's ``__init__`` (the facade users import) just above ``smile``, and ``_validation``,
``_lock``, ``plotting``, ``envs`` and ``callbacks`` on the ground floor with ``spaces``; the
compiled ``engine`` (used by the experiments, built on ``tabular`` and ``wrappers``) below
``skills``.

Every import counts, wherever it is written (module level or inside a function: a lazy import
is an import), and so does a module name passed as a string to ``importlib.import_module``
(in a module that calls it). Not counted: imports under ``if TYPE_CHECKING:`` (annotations
only, they never run) and the implicit import of a parent package. Modules may import each
other within a floor as long as no circle forms.

The option-kind registry (``smile_sb3.options``) names none of its clients: a package declares
the module of a kind (``smile_sb3.skills`` declares ``"network"`` -> ``smile_sb3.skills.dqn``,
which it also imports itself on first use) and the registry imports that module when a file
needs it, once every module has loaded.

The one exception is a deprecated name forwarded by a module ``__getattr__`` to where it moved
(resolved on first use, so nothing circles while modules load); the forwards are listed below,
so that a new one is a decision, and the old paths are checked to give the moved objects.
"""

from __future__ import annotations

import ast
import importlib
import warnings
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = {
    "smile_sb3": ROOT / "smile_sb3",
    "smile_sb3.envs": ROOT / "envs",
    "smile_sb3.callbacks": ROOT / "callbacks",
}
FACADE = "smile_sb3"
FLOORS: list[tuple[str, ...]] = [
    ("smile_sb3.cli",),
    ("smile_sb3.experiments", "smile_sb3.train", "smile_sb3.zoo", "smile_sb3._cli_common"),
    (FACADE,),
    ("smile_sb3.smile",),
    ("smile_sb3.skills",),
    ("smile_sb3.engine",),
    (
        "smile_sb3.wrappers",
        "smile_sb3.tabular",
        "smile_sb3.smdp_dqn",
        "smile_sb3.smdp_ppo",
        "smile_sb3.option_models",
    ),
    ("smile_sb3.options",),
    (
        "smile_sb3.spaces",
        "smile_sb3.model",
        "smile_sb3.interest",
        "smile_sb3.discovery",
        "smile_sb3._validation",
        "smile_sb3._lock",
        "smile_sb3.plotting",
        "smile_sb3.envs",
        "smile_sb3.callbacks",
    ),
]
EXPERIMENT_FLOORS: list[tuple[str, ...]] = [
    ("four_room", "compare", "sweep", "playworld", "generalize", "_common", "_engine"),
    ("report", "stats"),
    ("protocol",),
    ("runner",),
    ("analysis",),
    ("settings",),
    ("worlds",),
]
"""The rooms of ``smile_sb3.experiments`` (issue 24), top-down: the experiments (and the
deprecated forwarders ``_common`` / ``_engine``), the report and statistics, the protocol, the
runner, the exact analysis, the settings, and at the bottom the worlds beside Four-Room
(issue 20: MiniGrid maps); the package ``__init__`` imports nothing."""
FORWARDS = {
    ("smile_sb3.smdp_dqn.skill_learner", "smile_sb3.skills.dqn"),
    ("smile_sb3.smdp_dqn", "smile_sb3.skills.dqn"),
}
"""(module, target) of the deprecated forwards: upward imports in module ``__getattr__``."""


@dataclass(frozen=True)
class Edge:
    source: str
    target: str
    line: int
    forward: bool  # inside a module-level __getattr__


def package_modules() -> dict[str, Path]:
    """Module name -> file, for every ``.py`` file the package installs."""
    out: dict[str, Path] = {}
    for prefix, folder in SOURCES.items():
        for path in sorted(folder.rglob("*.py")):
            parts = list(path.relative_to(folder).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            name = ".".join([prefix, *parts])
            if prefix == "smile_sb3" and name.split(".")[1:2] in (["envs"], ["callbacks"]):
                continue  # not there (mapped from the top-level folders)
            out[name] = path
    return out


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def imports_of(source: str, module: str, is_package: bool, known: set[str]) -> list[Edge]:
    """The imports of ``module`` (its source text) that land on a module in ``known``."""
    tree = ast.parse(source)
    base = module if is_package else module.rpartition(".")[0]
    edges: list[Edge] = []
    dynamic = "import_module" in source or "__import__" in source

    def resolve(name: str, node: ast.AST, forward: bool) -> None:
        while name and name not in known:
            name = name.rpartition(".")[0]
        if name and name != module:
            edges.append(Edge(module, name, getattr(node, "lineno", 0), forward))

    def visit(node: ast.AST, forward: bool) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            for child in node.orelse:
                visit(child, forward)
            return
        if isinstance(node, ast.Import):
            for alias in node.names:
                resolve(alias.name, node, forward)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                anchor = base.split(".")
                anchor = anchor[: len(anchor) - node.level + 1]
                target = ".".join(anchor + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            for alias in node.names:
                full = f"{target}.{alias.name}"
                resolve(full if full in known else target, node, forward)
        elif dynamic and isinstance(node, ast.Constant) and isinstance(node.value, str):
            if node.value in known:
                resolve(node.value, node, forward)
        for child in ast.iter_child_nodes(node):
            is_getattr = (
                isinstance(child, ast.FunctionDef) and child.name == "__getattr__" and node is tree
            )
            visit(child, forward or is_getattr)

    visit(tree, False)
    return edges


def floor_of(module: str) -> int | None:
    if module == FACADE:
        return FLOORS.index((FACADE,))
    best: tuple[int, int] | None = None
    for i, names in enumerate(FLOORS):
        for prefix in names:
            if prefix != FACADE and (module == prefix or module.startswith(prefix + ".")):
                if best is None or len(prefix) > best[0]:
                    best = (len(prefix), i)
    return None if best is None else best[1]


def all_edges() -> list[Edge]:
    modules = package_modules()
    known = set(modules)
    edges: list[Edge] = []
    for name, path in modules.items():
        edges += imports_of(
            path.read_text(encoding="utf-8"), name, path.name == "__init__.py", known
        )
    return edges


def find_cycle(edges: list[Edge]) -> list[str] | None:
    graph: dict[str, set[str]] = {}
    for e in edges:
        graph.setdefault(e.source, set()).add(e.target)
    state: dict[str, int] = {}
    stack: list[str] = []

    def dfs(u: str) -> list[str] | None:
        state[u] = 1
        stack.append(u)
        for v in sorted(graph.get(u, ())):
            if state.get(v) == 1:
                return [*stack[stack.index(v) :], v]
            if v not in state:
                found = dfs(v)
                if found:
                    return found
        stack.pop()
        state[u] = 2
        return None

    for u in sorted(graph):
        if u not in state:
            found = dfs(u)
            if found:
                return found
    return None


# --- the walker itself ---------------------------------------------------------------------
def test_the_walker_sees_lazy_relative_and_dynamic_imports() -> None:
    known = {"pkg", "pkg.a", "pkg.b", "pkg.sub", "pkg.sub.c"}
    src = (
        "from typing import TYPE_CHECKING\n"
        "import importlib\n"
        "from pkg import b\n"
        "if TYPE_CHECKING:\n"
        "    from pkg.sub import c\n"
        "def f():\n"
        "    from .sub.c import X\n"
        "    importlib.import_module('pkg.sub')\n"
        "def __getattr__(name):\n"
        "    import pkg.sub.c\n"
    )
    edges = imports_of(src, "pkg.a", False, known)
    assert [(e.target, e.line, e.forward) for e in edges] == [
        ("pkg.b", 3, False),
        ("pkg.sub.c", 7, False),
        ("pkg.sub", 8, False),
        ("pkg.sub.c", 10, True),
    ]
    assert find_cycle([Edge("x", "y", 1, False), Edge("y", "z", 1, False)]) is None
    loop = [Edge("x", "y", 1, False), Edge("y", "z", 1, False), Edge("z", "x", 1, False)]
    assert find_cycle(loop) == ["x", "y", "z", "x"]


# --- the package ---------------------------------------------------------------------------
def test_every_module_has_a_floor() -> None:
    modules = package_modules()
    assert "smile_sb3.skills.base" in modules and "smile_sb3.envs.four_room" in modules
    missing = sorted(m for m in modules if floor_of(m) is None)
    assert not missing, f"place these modules on a floor in tests/test_imports.py: {missing}"


def _is_listed_forward(e: Edge) -> bool:
    return e.forward and (e.source, e.target) in FORWARDS


def _runs_up(e: Edge) -> bool:
    src, dst = floor_of(e.source), floor_of(e.target)
    assert src is not None and dst is not None, e
    return dst < src


def test_no_import_runs_up_a_floor() -> None:
    upward = [
        f"{e.source}:{e.line} imports {e.target} (floor {floor_of(e.source)} -> "
        f"{floor_of(e.target)})"
        for e in all_edges()
        if _runs_up(e) and not _is_listed_forward(e)
    ]
    assert not upward, "imports from a lower floor to a higher one:\n" + "\n".join(upward)


def test_no_import_circle() -> None:
    cycle = find_cycle([e for e in all_edges() if not _is_listed_forward(e)])
    assert cycle is None, "import circle: " + " -> ".join(cycle or [])


def test_the_deprecated_forwards_are_the_listed_ones() -> None:
    forwards = {(e.source, e.target) for e in all_edges() if e.forward and _runs_up(e)}
    assert forwards == FORWARDS


def _room(module: str) -> int | None:
    prefix = "smile_sb3.experiments."
    if not module.startswith(prefix):
        return None
    name = module[len(prefix) :]
    return next((i for i, room in enumerate(EXPERIMENT_FLOORS) if name in room), None)


def test_every_experiments_module_has_a_room() -> None:
    names = sorted(m for m in package_modules() if m.startswith("smile_sb3.experiments."))
    assert "smile_sb3.experiments.protocol" in names
    missing = [m for m in names if _room(m) is None]
    assert not missing, f"place these modules in EXPERIMENT_FLOORS: {missing}"


def test_the_experiments_rooms_import_downwards_only() -> None:
    """experiments > report / stats > protocol > runner > analysis > settings (issue 24)."""
    upward = []
    for e in all_edges():
        src, dst = _room(e.source), _room(e.target)
        if e.target == "smile_sb3.experiments" and e.source.startswith("smile_sb3.experiments."):
            continue  # the parent package, imported implicitly
        if src is not None and e.target == "smile_sb3.experiments":
            upward.append(f"{e.source}:{e.line} imports the experiments package")
        elif src is not None and dst is not None and dst < src:
            upward.append(f"{e.source}:{e.line} imports {e.target}")
    assert not upward, "imports up the experiments' rooms:\n" + "\n".join(upward)


def test_the_rooms_walk_would_see_an_upward_import() -> None:
    assert _room("smile_sb3.experiments.settings") > _room("smile_sb3.experiments.protocol")
    assert _room("smile_sb3.experiments.stats") < _room("smile_sb3.experiments.runner")
    assert _room("smile_sb3.smile") is None


@pytest.mark.parametrize(
    ("old", "new", "name"),
    [
        ("_common", "runner", "task_seed"),
        ("_common", "runner", "run_tasks"),
        ("_common", "settings", "add_dataclass_args"),
        ("_common", "stats", "bootstrap_ci"),
        ("_common", "analysis", "diffusion_times"),
        ("_engine", "settings", "check_engine"),
        ("_engine", "protocol", "choose_engine"),
    ],
)
def test_old_experiment_paths_give_the_moved_objects(old: str, new: str, name: str) -> None:
    module = importlib.import_module(f"smile_sb3.experiments.{old}")
    assert name in module.__all__
    with pytest.warns(DeprecationWarning, match=f"moved to smile_sb3.experiments.{new}"):
        obj = getattr(module, name)
    assert obj is getattr(importlib.import_module(f"smile_sb3.experiments.{new}"), name)
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        module.nothing  # noqa: B018


@pytest.mark.parametrize(
    ("old", "name"),
    [
        ("smile_sb3.smdp_dqn", "DQNSkillLearner"),
        ("smile_sb3.smdp_dqn", "NetworkOption"),
        ("smile_sb3.smdp_dqn.skill_learner", "DQNSkillLearner"),
        ("smile_sb3.smdp_dqn.skill_learner", "greedy_table"),
        ("smile_sb3.smdp_dqn.skill_learner", "space_to_json"),
    ],
)
def test_old_paths_give_the_moved_objects(old: str, name: str) -> None:
    module = importlib.import_module(old)
    assert name in module.__all__
    with pytest.warns(DeprecationWarning, match=f"moved to smile_sb3.skills.{name}"):
        obj = getattr(module, name)
    assert obj is getattr(importlib.import_module("smile_sb3.skills.dqn"), name)
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        module.nothing  # noqa: B018


def test_old_paths_without_a_warning() -> None:
    """Names that moved down a floor are plain re-exports where they were."""
    from smile_sb3 import skills, smile
    from smile_sb3._validation import check_gamma
    from smile_sb3.wrappers import options_wrapper

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert smile.TabularSkillLearner is skills.TabularSkillLearner
        assert smile.SkillLearner is skills.SkillLearner
        assert options_wrapper.check_gamma is check_gamma
        assert "check_gamma" in options_wrapper.__all__
        assert {"SkillLearner", "TabularSkillLearner"} <= set(smile.__all__)
