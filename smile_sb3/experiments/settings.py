"""The experiments' settings: one dataclass per concern, each field declared and documented once.

The ground floor of :mod:`smile_sb3.experiments` (it imports no other room of it). An
experiment's config (``FourRoomConfig``, ``CompareConfig``, ``SweepConfig``,
``PlayworldConfig``) inherits the settings it reads, adds its own fields, and sets its own
defaults of inherited ones with :func:`with_defaults`; its ``FIELD_ORDER`` is the order of its
command-line options (:func:`add_dataclass_args`) and of its ``results.json``'s ``config``.
:class:`ProtocolSettings` is everything :mod:`~smile_sb3.experiments.protocol` reads. Also here,
because the lower rooms read them: the method names, the seed keys (``KEY_*``), the engine
values and the one resolution of ``option_termination="auto"``.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import itertools
import json
import os
import textwrap
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np

from smile_sb3.discovery import SUBGOAL_RULES
from smile_sb3.envs import FourRoomEnv
from smile_sb3.experiments.worlds import UNSUPPORTED_RULES, minigrid_map
from smile_sb3.tabular import DEFAULT_MECHANISMS, PAPER_LITERAL, TIE_BREAKS

__all__ = [
    "ENGINES",
    "METHODS",
    "SMILE_FIELDS",
    "BudgetSettings",
    "DiffusionSettings",
    "FigureSettings",
    "GoalSettings",
    "MapsSettings",
    "ProtocolSettings",
    "RulesSettings",
    "RunSettings",
    "SetSettings",
    "SkillSettings",
    "TaskLearnerSettings",
    "add_config_parser",
    "add_dataclass_args",
    "check_choice",
    "check_engine",
    "check_ints",
    "check_jobs",
    "dataclass_field_docs",
    "dataclass_from_args",
    "development_engine_argument",
    "learner_arguments",
    "option_termination_argument",
    "results_config",
    "split_list",
    "task_learner_kwargs",
    "with_defaults",
]

T = TypeVar("T")

METHODS = ("q_learning", "random", "smile")
"""The three learners of Table 1, in the paper's order."""
Q = "q_learning"

# keys of the seed sequences (constants, so that seeds never depend on run order)
KEY_GOALS = 1
KEY_DEV_SMILE = 2
KEY_DEV_RANDOM = 3
KEY_RANDOM_SUBGOALS = 4
KEY_TASK = 5
KEY_BOOT = 6
KEY_REACQUIRE = 7
KEY_BOOT_RULES = 11
"""The bootstrap key of the subgoal-rule comparison and the sweep."""

SMILE_FIELDS = (
    *("babbling_episodes", "acquisition_episodes", "acquisition_episode_steps"),
    *("learning_rate", "exploration_rate", "gamma", "subgoal_rule"),
)
"""The settings fields (of :class:`BudgetSettings`, :class:`SkillSettings` and
:class:`TaskLearnerSettings`) that both worlds pass to :class:`~smile_sb3.SMILe` by name."""

ENGINES = ("compiled", "python")
"""The values of the experiments' ``engine`` field (``--engine``)."""
OPTION_TERMINATIONS = ("auto", "subgoal", "learned")


# --- checks --------------------------------------------------------------------------------------
def check_jobs(jobs: int) -> int:
    """Validate a ``--jobs`` value: ``>= 1``, or ``0`` / negative for "all CPUs".

    Returns:
        the number of worker processes to use.
    """
    if isinstance(jobs, bool) or not isinstance(jobs, (int, np.integer)):
        raise TypeError(f"jobs must be an int, got {jobs!r}")
    if jobs <= 0:
        return max(1, os.cpu_count() or 1)
    return int(jobs)


def check_engine(value: Any) -> str:
    """Return ``value`` if it is one of :data:`ENGINES`; raise ``ValueError`` otherwise.

    Example:
        >>> check_engine("python")
        'python'
    """
    if value not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(ENGINES)}, got {value!r}")
    return str(value)


def check_ints(obj: Any, names: Iterable[str], minimum: int) -> None:
    """Raise ``ValueError`` naming the first of the fields ``names`` not an int ``>= minimum``.

    Example:
        >>> check_ints(GoalSettings(goals=0), ("episodes", "goals"), 1)
        Traceback (most recent call last):
            ...
        ValueError: goals must be an integer >= 1, got 0
    """
    for name in names:
        v = getattr(obj, name)
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < minimum:
            raise ValueError(f"{name} must be an integer >= {minimum}, got {v!r}")


def check_choice(name: str, value: Any, choices: Sequence[str]) -> None:
    """Raise ``ValueError`` unless ``value`` is one of ``choices``, naming ``name``.

    Example:
        >>> check_choice("initiation", "most", ("learned", "all"))
        Traceback (most recent call last):
            ...
        ValueError: initiation must be 'learned' or 'all', got 'most'
    """
    if value not in choices:
        *rest, last = (repr(c) for c in choices)
        raise ValueError(f"{name} must be {', '.join(rest)} or {last}, got {value!r}")


def split_list(text: str) -> tuple[str, ...]:
    """The items of a comma-separated list, stripped, empty ones dropped.

    Example:
        >>> split_list(" a, b,,c ")
        ('a', 'b', 'c')
    """
    return tuple(t.strip() for t in str(text).split(",") if t.strip())


def task_learner_kwargs(cfg: Any) -> dict[str, Any]:
    """``OptionQLearning`` keyword arguments of an experiment's task learners.

    Reads the config's ``interrupt``, ``intra_option``, ``tie_break`` and ``paper_literal``
    fields (``paper_literal=True`` gives the paper's SMDP Q-learning with random ties, whatever
    the other three say) and raises ``ValueError`` naming a bad one.

    Example:
        >>> from types import SimpleNamespace as NS
        >>> task_learner_kwargs(NS(interrupt=True, intra_option=True, tie_break="primitives",
        ...                        paper_literal=True))
        {'interrupt': False, 'intra_option': False, 'tie_break': 'random'}
    """
    for name in ("interrupt", "intra_option", "paper_literal"):
        v = getattr(cfg, name)
        if not isinstance(v, bool):
            raise ValueError(f"{name} must be True or False, got {v!r}")
    if cfg.tie_break not in TIE_BREAKS:
        raise ValueError(f"tie_break must be one of {', '.join(TIE_BREAKS)}, got {cfg.tie_break!r}")
    if cfg.paper_literal:
        return dict(PAPER_LITERAL)
    return {
        "interrupt": cfg.interrupt,
        "intra_option": cfg.intra_option,
        "tie_break": cfg.tie_break,
    }


def learner_arguments(cfg: Any, seed: int) -> dict[str, Any]:
    """Keyword arguments of a task learner (``OptionQLearning`` or ``CompiledQLearning``):
    the config's ``learning_rate``, ``exploration_rate``, ``gamma``, the mechanisms of
    :func:`task_learner_kwargs`, and ``seed``.

    Example:
        >>> sorted(learner_arguments(TaskLearnerSettings(paper_literal=True), seed=3).items())
        ... # doctest: +NORMALIZE_WHITESPACE
        [('exploration_rate', 0.2), ('gamma', 0.95), ('interrupt', False), ('intra_option', False),
         ('learning_rate', 0.6), ('seed', 3), ('tie_break', 'random')]
    """
    return {
        "learning_rate": cfg.learning_rate,
        "exploration_rate": cfg.exploration_rate,
        "gamma": cfg.gamma,
        "seed": seed,
        **task_learner_kwargs(cfg),
    }


def development_engine_argument(engine: str) -> str:
    """The ``engine`` argument of :class:`~smile_sb3.SMILe` for an experiment's ``engine``:
    ``"auto"`` for ``"compiled"`` (the engine where the env and the phase allow, the Python path
    otherwise; the records say which ran), ``"python"`` for ``"python"``.

    Example:
        >>> development_engine_argument("compiled"), development_engine_argument("python")
        ('auto', 'python')
    """
    return "python" if check_engine(engine) == "python" else "auto"


def option_termination_argument(option_termination: str, paper_literal: bool) -> str | None:
    """The ``option_termination`` argument of :class:`~smile_sb3.SMILe` for a config's value.

    ``"auto"`` is the paper's ``"subgoal"`` with ``paper_literal``, and otherwise ``None``:
    SMILe's own default (``"learned"`` with the tabular skill learner), resolved by SMILe alone.

    Example:
        >>> option_termination_argument("auto", True), option_termination_argument("auto", False)
        ('subgoal', None)
    """
    check_choice("option_termination", option_termination, OPTION_TERMINATIONS)
    if option_termination != "auto":
        return option_termination
    return "subgoal" if paper_literal else None


# --- the settings --------------------------------------------------------------------------------
@dataclass
class RunSettings:
    """Where and how an experiment runs; none of these changes its results."""

    jobs: int = 1
    """worker processes (0: all CPUs); results do not depend on it"""
    out: str = "runs/experiment"
    """output folder"""
    progress: bool = True
    """show progress bars"""
    engine: str = "compiled"
    """development (SMILe's babbling and skill acquisition) and task learners: 'compiled' (the
    numba engine, smile_sb3.engine; a stage it cannot run falls back to 'python', saying why) or
    'python' (the wrappers, OptionsWrapper + OptionQLearning: the reference, the results of
    before the engine developed); the same semantics, results equal in distribution, not bit for
    bit; results.json's engines says which engine each stage used"""


@dataclass
class BudgetSettings:
    """Development seeds and SMILe's babbling and acquisition budget."""

    seeds: int = 5
    """development seeds (independent runs, each with its own option set; confidence intervals
    across them)"""
    babbling_episodes: int = 50
    """episodes per babbling phase (SMILe's default)"""
    acquisition_episodes: int = 200
    """episodes of one skill acquisition, SMILe's and the baselines' (SMILe's default)"""


@dataclass
class GoalSettings:
    """The Table 1 tasks: random goals, each learned from scratch."""

    goals: int = 1000
    """random goal states per map (the paper: 1000)"""
    episodes: int = 100
    """learning episodes per goal (the paper: 100)"""


@dataclass
class SetSettings:
    """The option sets of the Table 1 protocol."""

    seed: int = 0
    """base seed: every other seed (goals, development, tasks) is derived from it with
    np.random.SeedSequence"""
    skills: int = 4
    """options per set (the paper: 4)"""


@dataclass
class FigureSettings:
    """Whether the report draws its figures."""

    figures: bool = True
    """draw the PNG figures"""


@dataclass
class DiffusionSettings:
    """Whether the report computes diffusion times."""

    diffusion: bool = True
    """compute the exact diffusion time of every option set"""


@dataclass
class FourRoomKwargsSettings:
    """Experiments that pass more :class:`~smile_sb3.experiments.four_room.FourRoomConfig`
    fields to every Table 1 run (SMILe's arguments through its ``smile_kwargs``)."""

    four_room_kwargs: dict[str, Any] = field(default_factory=dict)
    """other FourRoomConfig fields, e.g. {"failure_prob": 0.1} or {"smile_kwargs":
    {"initiation_rule": "reaching"}}"""


@dataclass
class MapsSettings(FourRoomKwargsSettings):
    """Experiments that run the Table 1 protocol on several Four-Room maps."""

    maps: str = "13x13,10x10"
    """comma-separated Four-Room maps"""

    def map_list(self) -> tuple[str, ...]:
        """The maps, in order."""
        return split_list(self.maps)


@dataclass
class RulesSettings:
    """Experiments that compare subgoal rules (:mod:`smile_sb3.discovery`) on the same worlds."""

    rules: str = "smile,betweenness,eigenoptions,covering,random,hallways"
    """comma-separated subgoal rules (smile_sb3.discovery)"""

    def rule_list(self) -> tuple[str, ...]:
        """The rules, in order."""
        return split_list(self.rules)

    def check_rules(self) -> None:
        """Raise ``ValueError`` unless ``rules`` lists one or more of the known rules."""
        rules = self.rule_list()
        if not rules or any(r not in SUBGOAL_RULES for r in rules):
            raise ValueError(
                f"rules must be a comma-separated list of {sorted(SUBGOAL_RULES)}, got "
                f"{self.rules!r}"
            )


@dataclass
class TaskLearnerSettings:
    """The task learners (``OptionQLearning`` or ``CompiledQLearning``) with the paper's values."""

    learning_rate: float = 0.6
    """alpha of the task learners (the paper's Playworld value)"""
    exploration_rate: float = 0.2
    """epsilon of the task learners (the paper's Playworld value)"""
    interrupt: bool = DEFAULT_MECHANISMS["interrupt"]
    """task learners: interrupt options where another action is worth more (Sutton et al. 5)"""
    intra_option: bool = DEFAULT_MECHANISMS["intra_option"]
    """task learners: learn from the primitive steps inside options (Macro-Q, intra-option)"""
    tie_break: str = DEFAULT_MECHANISMS["tie_break"]
    """task learners: greedy ties 'random', 'primitives' (primitives first) or 'first'"""
    paper_literal: bool = False
    """task learners: the paper's SMDP Q-learning with random ties (overrides the three above);
    in Four-Room with option_termination 'auto' also the paper's option termination (at the
    subgoal only)"""
    gamma: float = 0.95
    """discount of the task learners, of option rewards and of SMILe (the paper's value)"""


@dataclass
class SkillSettings:
    """SMILe's skill acquisition, in both worlds."""

    acquisition_episode_steps: int = 200
    """decisions per acquisition episode, at most (SMILe's default: 200)"""
    max_option_steps: int = 1000
    """cap on one option execution in primitive steps, in development and tasks (SMILe's
    default: 1000; in Four-Room 0: none)"""
    subgoal_rule: str = "smile"
    """how SMILe chooses subgoals (smile_sb3.discovery): smile (Eq. 1-2, the paper),
    betweenness, eigenoptions, covering, random, hallways (a Four-Room oracle)"""


@dataclass
class ProtocolSettings(
    TaskLearnerSettings, SkillSettings, SetSettings, GoalSettings, BudgetSettings
):
    """What :mod:`~smile_sb3.experiments.protocol` reads: the Four-Room world, SMILe's
    development, the option sets, the goal tasks and their learners."""

    step_cap: int = 1000
    """TimeLimit of one task episode in primitive steps (0: none); 1000 as smile_sb3/FourRoom-v0"""
    goal_set: str = "nonstart"
    """goal distribution: 'nonstart' (uniform over free cells other than the start) or 'all'"""
    map: str = "13x13"
    """Four-Room map: '13x13' (Sutton, Precup & Singh 1999), '10x10', a generated map
    'family:seed' or an ASCII map; or a MiniGrid world 'minigrid:<env id>[@<layout seed>]'"""
    failure_prob: float = 0.3
    """probability that an action fails (the paper: 0.3; Four-Room only: MiniGrid worlds are
    deterministic)"""
    dev_episode_steps: int = 1000
    """TimeLimit of the task-free development env (as smile_sb3/FourRoom-v0)"""
    acquisition_start_walk: int = 50
    """SMILe and Random: max random-walk steps before each acquisition episode (SMILe default)"""
    initiation_coverage: float = 0.9
    """SMILe and Random: initiation set = most-visited states holding this share of visits"""
    acquisition_start: str = "reset"
    """SMILe and Random: where acquisition episodes start: 'reset' (the start corner, then the
    random walk; SMILe's procedure) or 'uniform' (a uniformly random free cell; a side
    experiment: SMILe's subgoals are kept and their options re-learned from such starts)"""
    initiation: str = "learned"
    """initiation sets in the tasks: 'learned' (SMILe's rule) or 'all' (every state but the
    subgoal; a side experiment, applied after development)"""
    interest_gamma: float = 0.9
    """SMILe: gamma of the global interest, Eq. 2 (SMILe's default)"""
    local_interest: str = "smile"
    """SMILe: local interest measure: smile (Eq. 1), entropy or controllability"""
    option_termination: str = "auto"
    """SMILe and Random options: 'learned' (beta = 1 also where the acquisition learned no
    value; the sweep's choice), 'subgoal' (the paper) or 'auto' (SMILe's default, or subgoal
    with paper_literal)"""
    smile_kwargs: dict[str, Any] = field(default_factory=dict)
    """other SMILe constructor arguments, e.g. {"min_prominence": 0.01}"""

    def validate(self) -> None:
        """Raise ``ValueError`` naming the first bad field."""
        check_ints(self, ("goals", "seeds", "episodes", "skills", "dev_episode_steps"), 1)
        check_ints(self, ("seed", "step_cap", "max_option_steps"), 0)
        task_learner_kwargs(self)
        check_choice("acquisition_start", self.acquisition_start, ("reset", "uniform"))
        option_termination_argument(self.option_termination, self.paper_literal)
        check_choice("initiation", self.initiation, ("learned", "all"))
        if self.subgoal_rule not in SUBGOAL_RULES:
            raise ValueError(
                f"subgoal_rule must be one of {sorted(SUBGOAL_RULES)}, got {self.subgoal_rule!r}"
            )
        check_choice("goal_set", self.goal_set, ("nonstart", "all"))
        if not 0.0 < self.learning_rate <= 1.0:
            raise ValueError(f"learning_rate must lie in (0, 1], got {self.learning_rate}")
        if not 0.0 <= self.exploration_rate <= 1.0:
            raise ValueError(f"exploration_rate must lie in [0, 1], got {self.exploration_rate}")
        if not 0.0 <= self.gamma < 1.0:
            raise ValueError(f"gamma must lie in [0, 1), got {self.gamma}")
        if not isinstance(self.smile_kwargs, dict):
            raise ValueError(f"smile_kwargs must be a dict, got {self.smile_kwargs!r}")
        if "subgoal_rule" in self.smile_kwargs:  # it would replace every rule of compare's run
            raise ValueError(
                f"smile_kwargs must not set subgoal_rule (got "
                f"{self.smile_kwargs['subgoal_rule']!r}): set the subgoal_rule field (compare and "
                f"generalize: name the rule in --rules)"
            )
        world = minigrid_map(self.map)  # ValueError / ImportError on a bad MiniGrid map
        if world is not None:
            self._validate_minigrid()
            n_free = 4 * world.free_cell_count()  # the goal cells' states (4 directions)
        else:
            n_free = FourRoomEnv(self.map).n_states  # ValueError on a bad map
        if self.skills > n_free - 1:
            raise ValueError(f"skills must be < {n_free} (free cells), got {self.skills}")

    def _validate_minigrid(self) -> None:
        """The settings a MiniGrid world (``map="minigrid:..."``) cannot take."""
        if self.step_cap < 1:
            raise ValueError(
                f"step_cap must be >= 1 on the MiniGrid world {self.map!r} (MiniGrid always "
                f"truncates: step_cap is its max_steps), got {self.step_cap}"
            )
        if self.goal_set != "nonstart":
            raise ValueError(
                f"goal_set must be 'nonstart' on the MiniGrid world {self.map!r} (its goals are "
                f"the free cells other than the start), got {self.goal_set!r}"
            )
        if self.acquisition_start != "reset":
            raise ValueError(
                f"acquisition_start must be 'reset' on the MiniGrid world {self.map!r} ('uniform' "
                f"starts are built for Four-Room maps), got {self.acquisition_start!r}"
            )
        if self.subgoal_rule in UNSUPPORTED_RULES:
            raise ValueError(
                f"subgoal_rule {self.subgoal_rule!r} cannot run on the MiniGrid world "
                f"{self.map!r}: {UNSUPPORTED_RULES[self.subgoal_rule]}"
            )

    def smile_arguments(self) -> dict[str, Any]:
        """Keyword arguments of :class:`~smile_sb3.SMILe` (development and Random options);
        ``engine`` from the config's ``engine`` field (:class:`RunSettings`; ``"compiled"`` for
        a config without one) through :func:`development_engine_argument`."""
        own = ("acquisition_start_walk", "initiation_coverage", "interest_gamma", "local_interest")
        kw = {k: getattr(self, k) for k in (*SMILE_FIELDS, *own)}
        kw["max_option_steps"] = self.option_cap
        kw["option_termination"] = option_termination_argument(
            self.option_termination, self.paper_literal
        )
        kw["engine"] = development_engine_argument(getattr(self, "engine", "compiled"))
        return {**kw, **self.smile_kwargs}

    @property
    def option_cap(self) -> int | None:
        """``max_option_steps`` as OptionsWrapper takes it (``None`` for 0)."""
        return self.max_option_steps or None


# --- configs as command lines (cleanRL style) ----------------------------------------------------
def with_defaults(**defaults: Any) -> Callable[[type[T]], type[T]]:
    """Class decorator (under ``@dataclass``): this config's defaults of inherited fields.

    The field keeps its declaration, type, place and docstring in the settings class that
    declares it; only its default changes here.

    Example:
        >>> @dataclass
        ... @with_defaults(out="runs/demo")
        ... class Demo(RunSettings):
        ...     pass
        >>> Demo().out, RunSettings().out
        ('runs/demo', 'runs/experiment')
    """

    def deco(cls: type[T]) -> type[T]:
        own = dict(inspect.get_annotations(cls))
        for name, value in defaults.items():
            base = next(
                (c for c in cls.__mro__[1:] if name in getattr(c, "__dataclass_fields__", {})),
                None,
            )
            if base is None:
                raise TypeError(f"with_defaults: {cls.__name__} inherits no field {name!r}")
            own[name] = base.__dataclass_fields__[name].type  # type: ignore[attr-defined]
            setattr(cls, name, value)
        cls.__annotations__ = own
        return cls

    return deco


def dataclass_field_docs(cls: type) -> dict[str, str]:
    """The one-line docstrings written under the fields of a dataclass and of its bases.

    Example:
        >>> sorted(dataclass_field_docs(FigureSettings).items())
        [('figures', 'draw the PNG figures')]
    """
    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        try:
            src = textwrap.dedent(inspect.getsource(klass))
        except (OSError, TypeError):
            continue
        tree = ast.parse(src)
        body = next((n.body for n in tree.body if isinstance(n, ast.ClassDef)), [])
        for a, b in itertools.pairwise(body):
            if (
                isinstance(a, ast.AnnAssign)
                and isinstance(a.target, ast.Name)
                and isinstance(b, ast.Expr)
                and isinstance(b.value, ast.Constant)
                and isinstance(b.value.value, str)
            ):
                docs[a.target.id] = " ".join(b.value.value.split())
    if dataclasses.is_dataclass(cls):  # its fields only, not its class variables
        names = {f.name for f in dataclasses.fields(cls)}
        docs = {k: v for k, v in docs.items() if k in names}
    return docs


def _field_order(cls: type) -> list[str]:
    order = getattr(cls, "FIELD_ORDER", None)
    return list(order) if order else [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]


def results_config(cfg: Any, drop: Iterable[str]) -> dict[str, Any]:
    """The fields of ``cfg`` that determine its results, in its ``FIELD_ORDER``.

    Example:
        >>> results_config(RunSettings(), ("jobs", "out"))
        {'progress': True, 'engine': 'compiled'}
    """
    d = dataclasses.asdict(cfg)
    skipped = set(drop)
    return {k: d[k] for k in _field_order(type(cfg)) if k not in skipped}


def add_dataclass_args(
    parser: Any,
    cls: type,
    skip: Iterable[str] = (),
    *,
    only: Iterable[str] | None = None,
    overrides: Mapping[str, Mapping[str, Any]] | None = None,
) -> None:
    """Add one ``--field-name`` option per field of the dataclass ``cls`` to ``parser``.

    The type comes from the default value (``int``, ``float``, ``str``; ``bool`` becomes a
    ``--name`` / ``--no-name`` pair; ``dict`` is parsed as JSON), the help from the field's
    docstring (:func:`dataclass_field_docs`, the settings class that declares it), and the
    default from the dataclass.

    Args:
        parser: the ``argparse`` parser to add the options to.
        cls: the dataclass (its fields must all have defaults).
        skip: fields that get no option.
        only: the fields that get an option, in this order (default: every field, in the
            config's ``FIELD_ORDER`` or the order of the dataclass).
        overrides: per field, ``add_argument`` keyword arguments that replace the generated
            ones (e.g. ``type``, ``help``, ``metavar``, ``choices``).
    """
    docs = dataclass_field_docs(cls)
    skipped = set(skip)
    inst = cls()
    names = _field_order(cls) if only is None else list(only)
    for name in names:
        if name in skipped:
            continue
        default = getattr(inst, name)
        text = docs.get(name, "").replace("``", "").rstrip(".")
        kwargs: dict[str, Any] = {"default": default, "help": f"{text} (default: {default})"}
        if isinstance(default, bool):
            kwargs["action"] = argparse.BooleanOptionalAction
        elif isinstance(default, dict):
            kwargs.update(type=json.loads, default=dict(default), metavar="JSON")
            kwargs["help"] = f"{text} (a JSON object; default: {json.dumps(default)})"
        else:
            kwargs["type"] = type(default)
        kwargs.update((overrides or {}).get(name, {}))
        parser.add_argument("--" + name.replace("_", "-"), **kwargs)


def add_config_parser(
    subparsers: Any, cls: type, run_cli: Callable[[Any], int], name: str, **texts: Any
) -> Any:
    """Register the sub-command ``name`` (``texts``: ``add_parser``'s ``help`` and
    ``description``; ``overrides``: :func:`add_dataclass_args`', default :data:`CHOICES`), with
    one option per field of the config ``cls``, run by ``run_cli(args)``; return its parser."""
    overrides = texts.pop("overrides", CHOICES)
    p = subparsers.add_parser(name, **texts)
    add_dataclass_args(p, cls, overrides=overrides)
    p.set_defaults(func=run_cli)
    return p


def dataclass_from_args(cls: type[T], args: Any, **extra: Any) -> T:
    """Build the dataclass ``cls`` from an ``argparse.Namespace`` made by
    :func:`add_dataclass_args` (fields not on ``args`` keep their defaults)."""
    names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
    kwargs = {k: getattr(args, k) for k in names if hasattr(args, k)}
    kwargs.update(extra)
    return cls(**kwargs)


CHOICES: dict[str, dict[str, Any]] = {
    "tie_break": {"choices": TIE_BREAKS},
    "engine": {"choices": ENGINES},
    "option_termination": {"choices": OPTION_TERMINATIONS},
}
"""``add_dataclass_args`` overrides of the settings fields with a fixed set of values."""
