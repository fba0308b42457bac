"""The SMILe development loop (Algorithm 1): babbling -> motivating -> skill acquisition."""

from __future__ import annotations

import dataclasses
import inspect
import io
import json
import os
import time
import warnings
import zipfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np

from smile_sb3._validation import check_gamma, check_int, check_rate
from smile_sb3.callbacks.development import (
    DevelopmentCallback,
    DevelopmentCallbackList,
    DevelopmentProgressBar,
)
from smile_sb3.discovery import DiscoveryContext, get_subgoal_rule
from smile_sb3.interest import get_local_interest, select_solver
from smile_sb3.model import TransitionModel
from smile_sb3.option_models import SparseDynamics, one_option_model
from smile_sb3.options import (
    Option,
    OptionSet,
    OptionsFileError,
    atomic_write_bytes,
    env_identity,
)
from smile_sb3.skills.base import AcquiredSkill, AcquisitionSettings, SkillLearner, SkillTask
from smile_sb3.skills.tabular import TabularSkillLearner
from smile_sb3.spaces import PerState, StateIndexer
from smile_sb3.wrappers.options_wrapper import OptionsWrapper

if TYPE_CHECKING:  # the engine (numba) is imported when it runs, not with smile_sb3
    from smile_sb3.engine import EngineEnv, OptionArrays, TabularWorld

__all__ = [
    "ENGINES",
    "IterationRecord",
    "SMILe",
    "SkillLearner",
    "TabularSkillLearner",
    "read_checkpoint",
]

ENGINES = ("auto", "compiled", "python")
"""The values of ``SMILe(engine=...)`` (``smile-sb3 develop --engine``)."""

CHECKPOINT_VERSION = 1
_CUSTOM = "<custom callable>"
INITIATION_RULES = ("most_visited", "all", "reaching")
"""The built-in ``initiation_rule`` values of :class:`SMILe`."""
_PHASE = {"babbling": 1, "acquisition": 2, "motivating": 3}


@dataclass
class IterationRecord:
    """What one development iteration did (one record per iteration, in ``SMILe.records``).

    Example:
        >>> rec = IterationRecord(iteration=0, subgoal=38)
        >>> IterationRecord.from_dict(rec.to_dict()) == rec
        True
    """

    iteration: int
    """Index of the iteration (= number of options before it)."""
    babbling_phases: int = 0
    """Babbling phases run in this iteration (1 + the repeated ones)."""
    repeated_babbling: int = 0
    """How many times the motivating phase found nothing interesting and babbling was redone."""
    n_states: int = 0
    """Number of states of the state space (the length of the dense views below)."""
    visited_states: list[int] = field(default_factory=list)
    """The states of the last babbling phase's model (left or entered), sorted: only these
    are stored, so that a record's size grows with what the agent visited."""
    visited_counts: list[int] = field(default_factory=list)
    """Decisions taken from each of ``visited_states`` in the last babbling phase."""
    visited_local_interest: list[float] = field(default_factory=list)
    """``rho`` of the last motivating phase at each of ``visited_states``."""
    visited_interest: list[float] = field(default_factory=list)
    """``I`` of the last motivating phase at each of ``visited_states``."""
    subgoal: int | None = None
    """The chosen subgoal, or ``None`` if nothing interesting was found."""
    prominence: float = 0.0
    """Prominence of the interest maximum (see :func:`smile_sb3.interest.choose_subgoal`)."""
    argmax_state: int | None = None
    """``argmax I`` over all modelled states, known subgoals included (shows boredom)."""
    interest_solver: str = ""
    """Solver of Eq. 2 in the last motivating phase: ``"direct"`` or ``"iterative"`` (chosen by
    the number of states, see :func:`smile_sb3.interest.select_solver`)."""
    events: dict[str, int] = field(default_factory=dict)
    """Counts of ``info["events"]`` names seen in the last babbling phase (if the env has any),
    on every primitive step, inside options too (the wrapper's ``info["option_events"]``)."""
    steps: dict[str, int] = field(default_factory=dict)
    """Primitive steps / decisions / episodes per phase."""
    initiation_size: int = 0
    """Number of states in the new option's initiation set."""
    seconds: dict[str, float] = field(default_factory=dict)
    """Wall time per phase (not part of determinism checks)."""
    subgoal_rule: str = "smile"
    """The subgoal rule that chose ``subgoal`` (see :mod:`smile_sb3.discovery`)."""
    visited_rule_scores: list[float | None] = field(default_factory=list)
    """For a rule other than ``"smile"``: its score at each of ``visited_states`` (``None``
    where it gives none); the SMILe rule's scores are ``visited_interest``."""
    engines: dict[str, str] = field(default_factory=dict)
    """Where each phase ran: ``{"babbling": ..., "acquisition": ...}``, each ``"compiled"``
    (the numba engine) or ``"python"`` (the wrappers; see ``SMILe(engine=...)``)."""
    warnings: list[str] = field(default_factory=list)
    """Why the iteration's skill may be useless (also warned): an empty initiation set (it
    can start nowhere), or a subgoal reached in none of the acquisition episodes."""

    # --- dense views over all n_states states (built on access; large for large spaces) ---
    def dense(self, name: str) -> np.ndarray:
        """``"babbling_counts"``, ``"local_interest"``, ``"interest"`` or ``"rule_scores"`` over
        all states.

        Counts and ``rho`` are 0 outside ``visited_states``, ``I`` and scores are ``nan`` there.

        Example:
            >>> rec = IterationRecord(0, n_states=4, visited_states=[1, 3],
            ...                       visited_interest=[0.5, 2.0])
            >>> rec.dense("interest").tolist()
            [nan, 0.5, nan, 2.0]
            >>> rec.interest
            [None, 0.5, None, 2.0]
        """
        sparse = {
            "babbling_counts": (self.visited_counts, 0, np.int64),
            "local_interest": (self.visited_local_interest, 0.0, np.float64),
            "interest": (self.visited_interest, np.nan, np.float64),
            "rule_scores": (
                [np.nan if v is None else v for v in self.visited_rule_scores],
                np.nan,
                np.float64,
            ),
        }
        if name not in sparse:
            raise ValueError(f"name must be one of {sorted(sparse)}, got {name!r}")
        values, fill, dtype = sparse[name]
        n = max(self.n_states, max(self.visited_states, default=-1) + 1)
        out = np.full(n, fill, dtype=dtype)
        if values:
            out[np.asarray(self.visited_states, dtype=np.int64)] = values
        return out

    @property
    def babbling_counts(self) -> list[int]:
        """Decisions taken from each state in the last babbling phase, length ``n_states``."""
        return self.dense("babbling_counts").tolist()  # type: ignore[no-any-return]

    @property
    def local_interest(self) -> list[float]:
        """``rho`` of the last motivating phase, length ``n_states`` (0 outside the visited)."""
        return self.dense("local_interest").tolist()  # type: ignore[no-any-return]

    @property
    def interest(self) -> list[float | None]:
        """``I`` of the last motivating phase, length ``n_states`` (``None`` where unvisited)."""
        if not self.visited_interest:
            return []
        return [None if np.isnan(v) else v for v in self.dense("interest").tolist()]

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> IterationRecord:
        """The record of :meth:`to_dict`; also reads the dense lists of older versions."""
        d = dict(d)
        old = {k: d.pop(k) for k in ("babbling_counts", "local_interest", "interest") if k in d}
        if old and "visited_states" not in d:
            counts, rho, I_ = (
                old.get(k) or [] for k in ("babbling_counts", "local_interest", "interest")
            )
            n = max(len(counts), len(rho), len(I_))
            if I_:
                states = [s for s, v in enumerate(I_) if v is not None]
            else:
                states = [s for s, c in enumerate(counts) if c]
            d.update(
                n_states=n,
                visited_states=states,
                visited_counts=[int(counts[s]) for s in states] if counts else [],
                visited_local_interest=[float(rho[s]) for s in states] if rho else [],
                visited_interest=[float(I_[s]) for s in states] if I_ else [],
            )
        return cls(**d)


def _babbling_rng(seed: int) -> np.random.Generator:
    """The generator of the Python path's babbling choices (one ``integers(n)`` per decision;
    a seam for the tests that align it with the engine's stream)."""
    return np.random.default_rng(seed)


class SMILe:
    """SMILe: Self-Motivated Incremental Learning (Bonarini, Lazaric & Restelli, SAB 2006).

    Algorithm 1, repeated once per skill: *babbling* (uniformly random admissible actions of
    ``O^k``, counting decision-level transitions), *motivating* (local interest ``rho``, Eq. 1,
    propagated by Eq. 2; subgoal = ``argmax I``, or babble again if ``I`` is flat) and *skill
    acquisition* (SMDP Q-learning, Eq. 3, of an option over ``O^{k-1}`` that reaches the
    subgoal). The paper gives the learning parameters (alpha 0.6, epsilon 0.2, gamma 0.95) and
    the structure; the other constants are ours, documented here, each a parameter.

    Args:
        env: a Gymnasium env with a ``Discrete`` action space and a discrete observation space
            (put a ``TimeLimit`` inside: babbling episodes end on truncation too).
        seed: seed of everything (``None``: drawn once, kept in ``self.seed``).
        babbling_episodes: episodes per babbling phase.
        babbling_episode_steps: decisions per babbling episode (at most).
        interest_gamma: gamma of Eq. 2, in ``[0, 1)``.
        local_interest: ``"smile"`` (Eq. 1), ``"entropy"``, ``"controllability"``, or a callable.
        subgoal_rule: how the motivating phase chooses the subgoal: ``"smile"`` (the paper:
            Eq. 1-2 with ``local_interest``), ``"smile_betweenness"`` (Eq. 1-2 weighted by
            betweenness centrality, beyond the paper), ``"betweenness"``, ``"eigenoptions"``,
            ``"covering"``, ``"random"``, ``"hallways"`` (a Four-Room oracle), or a callable
            ``(DiscoveryContext) -> RuleResult``; see :mod:`smile_sb3.discovery`.
        min_visits: a state is a subgoal candidate if it was left at least this often while
            babbling.
        min_prominence: flatness threshold; below it "no interesting state can be identified"
            and babbling is repeated (see :func:`smile_sb3.interest.choose_subgoal`).
        max_repeated_babbling: babbling repeats per iteration before development stops (the
            interest function has flattened).
        exclude_known_subgoals: never choose an existing option's subgoal again.
        acquisition_episodes: episodes of the skill acquisition phase.
        acquisition_episode_steps: decisions per acquisition episode (at most).
        acquisition_start_walk: maximal length of the random walk (primitive steps) that starts
            each acquisition episode.
        learning_rate: alpha of Eq. 3.
        exploration_rate: epsilon of the acquisition phase.
        gamma: gamma of Eq. 3 and of the options' reward sums.
        intrinsic_reward: reward paid at the subgoal.
        initiation_rule: ``"most_visited"`` (the paper's: states most visited during
            acquisition), ``"all"`` (every state but the subgoal), ``"reaching"`` (beyond the
            paper: the most-visited states from which the learned option, run on the babbling
            model's estimated dynamics, reaches its subgoal within ``acquisition_episode_steps``
            primitive steps with probability >= 0.5, see :meth:`reaches_on_model`: states where
            the greedy policy loops, stops elsewhere or detours are left out; no environment
            step), or a callable ``(visit_counts, subgoal) -> bool mask``.
        option_termination: ``"subgoal"`` (the paper: ``beta = 1`` only at the subgoal) or
            ``"learned"`` (also ``beta = 1`` in states where the acquisition phase propagated no
            subgoal value, ``max_a Q(s, a) <= 0``: there the greedy policy is an arbitrary
            tie-break and can loop until ``max_option_steps``; such states are also left out of
            the initiation set; tabular learner only). ``None`` (the default): ``"learned"``
            where the skill learner supports it (the tabular one), else ``"subgoal"``; chosen
            by the sweep of ``smile-sb3 reproduce sweep`` (``benchmarks/sweep.md``).
            :attr:`option_termination` holds the resolved value.
        initiation_coverage: the initiation set is the smallest set of most-visited states
            (during acquisition) holding this fraction of the visits.
        max_option_steps: cap on one option execution (see :class:`~smile_sb3.OptionsWrapper`).
        skill_learner: how skills are learned: a :class:`~smile_sb3.skills.SkillLearner`
            (default :class:`~smile_sb3.skills.TabularSkillLearner`), handed a
            :class:`~smile_sb3.skills.SkillTask` (the env, ``O^k``, the indexer, the subgoal
            and :attr:`acquisition_settings`) and a seed.
        checkpoint_dir: if set, a checkpoint is written there (atomically) after every skill.
        engine: where babbling and skill acquisition run: ``"auto"`` (the default) on the
            compiled engine (:mod:`smile_sb3.engine`) where the env describes itself
            (:meth:`~smile_sb3.engine.TabularWorld.from_env`: ``transition_matrix()`` +
            ``tabular_description()``, a toy-text ``P``, or the state hook ``get_state()`` /
            ``set_state()``), with no wrapper around it but ``TimeLimit`` and the like
            (:data:`~smile_sb3.engine.development.SAFE_WRAPPERS`), and where the phase's learner
            and options can run there (the tabular skill learner; tabular options), on the
            Python path otherwise (:attr:`engine_reason` says why); ``"compiled"``: always the
            engine (a clear error where it cannot); ``"python"``: always the wrappers (the
            reference). Both paths have the same semantics; their random numbers differ, so
            results agree in distribution, not bit for bit (``IterationRecord.engines`` says
            where each phase ran).
        world: the :class:`~smile_sb3.engine.TabularWorld` of ``env`` for the engine, for an
            env that cannot describe itself (e.g. ``smile_sb3.engine.tabulate(env)`` of a
            deterministic one); it must be the world of ``env`` as wrapped.

    Example:
        >>> import gymnasium as gym, smile_sb3
        >>> agent = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=0, babbling_episodes=2,
        ...               acquisition_episodes=20)
        >>> options = agent.develop(n_skills=1)
        >>> len(options), options[0].subgoal == agent.records[0].subgoal
        (1, True)
    """

    def __init__(
        self,
        env: gym.Env[Any, Any],
        seed: int | None = None,
        *,
        babbling_episodes: int = 50,
        babbling_episode_steps: int = 1000,
        interest_gamma: float = 0.9,
        local_interest: str | Callable[..., np.ndarray] = "smile",
        subgoal_rule: str | Callable[..., Any] = "smile",
        min_visits: int = 5,
        min_prominence: float = 0.02,
        max_repeated_babbling: int = 3,
        exclude_known_subgoals: bool = True,
        acquisition_episodes: int = 200,
        acquisition_episode_steps: int = 200,
        acquisition_start_walk: int = 50,
        learning_rate: float = 0.6,
        exploration_rate: float = 0.2,
        gamma: float = 0.95,
        intrinsic_reward: float = 1.0,
        initiation_coverage: float = 0.9,
        initiation_rule: str | Callable[[np.ndarray, int], np.ndarray] = "most_visited",
        option_termination: str | None = None,
        max_option_steps: int | None = 1000,
        skill_learner: SkillLearner | None = None,
        checkpoint_dir: str | os.PathLike[str] | None = None,
        engine: str = "auto",
        world: TabularWorld | None = None,
    ) -> None:
        if not isinstance(env, gym.Env):
            raise TypeError(f"env must be a gymnasium.Env, got {type(env).__name__}")
        if not isinstance(env.action_space, gym.spaces.Discrete):
            raise TypeError(
                f"SMILe needs a Discrete primitive action space, got {env.action_space}"
            )
        self.indexer = StateIndexer(env.observation_space)  # TypeError on other spaces
        ints = {
            "babbling_episodes": (babbling_episodes, 1),
            "babbling_episode_steps": (babbling_episode_steps, 1),
            "min_visits": (min_visits, 1),
            "max_repeated_babbling": (max_repeated_babbling, 0),
            "acquisition_episodes": (acquisition_episodes, 1),
            "acquisition_episode_steps": (acquisition_episode_steps, 1),
            "acquisition_start_walk": (acquisition_start_walk, 0),
        }
        for name, (val, lo) in ints.items():
            check_int(val, name, lo)
        if not callable(initiation_rule) and initiation_rule not in INITIATION_RULES:
            raise ValueError(
                "initiation_rule must be 'most_visited', 'all', 'reaching' or a callable "
                f"(visit_counts, subgoal) -> bool mask, got {initiation_rule!r}"
            )
        if option_termination not in (None, "subgoal", "learned"):
            raise ValueError(
                "option_termination must be 'subgoal', 'learned' or None (learned where the "
                f"skill learner supports it), got {option_termination!r}"
            )
        numbers: tuple[tuple[str, Any], ...] = (
            ("initiation_coverage", initiation_coverage),
            ("min_prominence", min_prominence),
            ("intrinsic_reward", intrinsic_reward),
        )
        for name, val in numbers:
            if isinstance(val, bool) or not isinstance(val, (int, float, np.number)):
                raise TypeError(f"{name} must be a number, got {val!r}")
        if not 0.0 < float(initiation_coverage) <= 1.0:
            raise ValueError(f"initiation_coverage must lie in (0, 1], got {initiation_coverage}")
        if float(min_prominence) < 0:
            raise ValueError(f"min_prominence must be >= 0, got {min_prominence}")
        if not float(intrinsic_reward) > 0:
            raise ValueError(
                f"intrinsic_reward must be > 0 (the reward of reaching the subgoal), got "
                f"{intrinsic_reward!r}"
            )
        check_int(max_option_steps, "max_option_steps", 1, allow_none=True)
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer))):
            raise TypeError(f"seed must be an int or None, got {seed!r}")
        if skill_learner is not None and not isinstance(skill_learner, SkillLearner):
            raise TypeError(
                "skill_learner must have an acquire(task, seed) method (see "
                f"smile_sb3.skills.SkillLearner), got {type(skill_learner).__name__}"
            )
        learner: SkillLearner = skill_learner or TabularSkillLearner()
        try:
            inspect.signature(learner.acquire).bind(None, 0)
        except TypeError:
            raise TypeError(
                "skill_learner.acquire must take (task, seed) (see smile_sb3.skills.SkillLearner; "
                "the earlier form (agent, subgoal, seed, visit_counts) is gone), got "
                f"{type(learner).__name__}.acquire{inspect.signature(learner.acquire)}"
            ) from None
        supported = getattr(learner, "option_terminations", ("subgoal",))
        if option_termination is None:
            option_termination = "learned" if "learned" in supported else "subgoal"
        if option_termination not in supported:
            raise ValueError(
                f"option_termination={option_termination!r} needs the tabular skill learner (it "
                "reads the learned Q table) or one that lists it in option_terminations, got "
                f"{type(learner).__name__}"
            )
        get_local_interest(local_interest)  # ValueError on an unknown name
        get_subgoal_rule(subgoal_rule)  # ValueError on an unknown name
        if engine not in ENGINES:
            raise ValueError(
                f"engine must be one of {', '.join(map(repr, ENGINES))}, got {engine!r}"
            )
        if world is not None and engine == "python":
            raise ValueError(
                "world= is the compiled engine's description of env; with engine='python' it "
                "would be ignored: drop it, or use engine='auto' or 'compiled'"
            )
        if engine == "compiled" and not getattr(learner, "engine_acquisition", False):
            raise ValueError(
                f"engine='compiled' runs skill acquisition on the engine, which "
                f"{type(learner).__name__} does not (only TabularSkillLearner does): use "
                "engine='auto' (babbling compiled, acquisition on the Python path) or 'python'"
            )
        self.env = env
        if seed is None:
            seed = int(np.random.SeedSequence().generate_state(1)[0])
        self.seed = int(seed)
        self.babbling_episodes = int(babbling_episodes)
        self.babbling_episode_steps = int(babbling_episode_steps)
        self.interest_gamma = check_gamma(interest_gamma, "interest_gamma")
        self.local_interest = local_interest
        self.subgoal_rule = subgoal_rule
        self.min_visits = int(min_visits)
        self.min_prominence = float(min_prominence)
        self.max_repeated_babbling = int(max_repeated_babbling)
        self.exclude_known_subgoals = bool(exclude_known_subgoals)
        self.acquisition_episodes = int(acquisition_episodes)
        self.acquisition_episode_steps = int(acquisition_episode_steps)
        self.acquisition_start_walk = int(acquisition_start_walk)
        self.learning_rate = check_rate(learning_rate, "learning_rate", lo_open=True)
        self.exploration_rate = check_rate(exploration_rate, "exploration_rate", lo_open=False)
        self.gamma = check_gamma(gamma)
        self.intrinsic_reward = float(intrinsic_reward)
        self.initiation_coverage = float(initiation_coverage)
        self.initiation_rule = initiation_rule
        self.option_termination = option_termination
        self.max_option_steps = max_option_steps
        self.skill_learner = learner
        self.checkpoint_dir = None if checkpoint_dir is None else Path(checkpoint_dir)
        self.options = OptionSet(
            int(env.action_space.n),
            self.indexer.n_states,
            self.indexer.signature(),
            env_id=env_identity(env)[0],
            env_kwargs=env_identity(env)[1],
        )
        self.records: list[IterationRecord] = []
        self.run_info: dict[str, Any] = {}
        """What made this run, saved in the checkpoint as it is (JSON): ``smile-sb3 develop``
        keeps its env id, env kwargs, skills and learner there, which ``--resume`` reuses."""
        self.model: TransitionModel | None = None
        self.flattened = False
        self.engine = engine
        self.world = world
        self.engine_reason: str | None = None
        """Why ``engine="auto"`` runs a phase on the Python path (``None``: it has not)."""
        self._engine_env: EngineEnv | None = None
        self._engine_checked = False
        if engine == "compiled":
            self.engine_env()  # a clear error now, not in the first phase

    # --- configuration (for checkpoints) -------------------------------------------------
    _CONFIG = (
        "seed",
        "babbling_episodes",
        "babbling_episode_steps",
        "interest_gamma",
        "min_visits",
        "min_prominence",
        "max_repeated_babbling",
        "exclude_known_subgoals",
        "acquisition_episodes",
        "acquisition_episode_steps",
        "acquisition_start_walk",
        "learning_rate",
        "exploration_rate",
        "gamma",
        "intrinsic_reward",
        "initiation_coverage",
        "option_termination",
        "max_option_steps",
        "engine",
    )

    def get_config(self) -> dict[str, Any]:
        cfg = {k: getattr(self, k) for k in self._CONFIG}
        for key in ("local_interest", "initiation_rule", "subgoal_rule"):
            val = getattr(self, key)
            cfg[key] = val if isinstance(val, str) else _CUSTOM
        learner = self.skill_learner
        cfg["skill_learner"] = (
            "tabular"
            if type(learner) is TabularSkillLearner and learner.is_paper_learner
            else _CUSTOM
        )
        cfg["world"] = None if self.world is None else _CUSTOM
        return cfg

    @property
    def acquisition_settings(self) -> AcquisitionSettings:
        """The settings handed to the skill learner (from this agent's parameters)."""
        return AcquisitionSettings(
            episodes=self.acquisition_episodes,
            episode_steps=self.acquisition_episode_steps,
            start_walk=self.acquisition_start_walk,
            learning_rate=self.learning_rate,
            exploration_rate=self.exploration_rate,
            gamma=self.gamma,
            intrinsic_reward=self.intrinsic_reward,
            max_option_steps=self.max_option_steps,
            option_termination=self.option_termination,
        )

    def _seed(self, iteration: int, phase: str, attempt: int) -> int:
        ss = np.random.SeedSequence([self.seed, iteration, _PHASE[phase], attempt])
        return int(ss.generate_state(1)[0])

    def _n_states(self) -> int:
        return self.indexer.n_states

    # --- the engine ------------------------------------------------------------------------
    def engine_env(self) -> EngineEnv | None:
        """The compiled engine's view of :attr:`env` (world and step cap), or ``None`` where
        the phases run on the Python path (``engine="python"``, or ``"auto"`` and the env cannot
        describe itself: :attr:`engine_reason` says why). Made once.

        Raises:
            smile_sb3.engine.WorldDescriptionError: ``engine="compiled"`` and the env cannot be
                run on the engine (the message says why and what to do).
        """
        if self.engine == "python":
            return None
        if not self._engine_checked:
            from smile_sb3.engine import EngineEnv, WorldDescriptionError

            try:
                self._engine_env = EngineEnv.of(self.env, self.world)
            except (WorldDescriptionError, ValueError) as exc:
                if self.engine == "compiled":
                    raise
                self.engine_reason = str(exc)
            self._engine_checked = True
        return self._engine_env

    def _engine_options(self, phase: str) -> tuple[EngineEnv, OptionArrays] | None:
        """The engine and ``O^k`` as arrays for ``phase``, or ``None`` for the Python path."""
        eng = self.engine_env()
        if eng is None:
            return None
        from smile_sb3.engine import OptionArrays

        try:
            arrays = OptionArrays(
                self.options,
                eng.world.n_observations,
                eng.world.n_actions,
                self.indexer.observation,
            )
        except (TypeError, ValueError) as exc:
            if self.engine == "compiled":
                raise TypeError(f"engine='compiled' cannot run {phase}: {exc}") from exc
            self.engine_reason = f"{phase}: {exc}"
            return None
        return eng, arrays

    # --- phases --------------------------------------------------------------------------
    def babble(self, seed: int, record: IterationRecord | None = None) -> TransitionModel:
        """One babbling phase with ``O^k``; returns the decision-level transition model.

        On the compiled engine where it can (see ``engine``), on the ``OptionsWrapper``
        otherwise: the same decisions, counts and events in distribution.
        """
        compiled = self._engine_options("babbling")
        if compiled is not None:
            from smile_sb3.engine.development import babble

            res = babble(
                *compiled,
                seed=seed,
                episodes=self.babbling_episodes,
                episode_steps=self.babbling_episode_steps,
                max_option_steps=self.max_option_steps,
                gamma=self.gamma,
            )
            model, prims, decisions, events = (
                res.model,
                res.primitive_steps,
                res.decisions,
                res.events,
            )
        else:
            model, prims, decisions, events = self._babble_python(seed)
        if record is not None:
            states = model.states()
            record.n_states = max(self._n_states(), model.n_states)
            record.visited_states = states.tolist()
            record.visited_counts = model.out_counts(states).astype(np.int64).tolist()
            record.events = dict(sorted(events.items()))
            record.steps["babbling_primitive"] = record.steps.get("babbling_primitive", 0) + prims
            record.steps["babbling_decisions"] = (
                record.steps.get("babbling_decisions", 0) + decisions
            )
            record.steps["babbling_episodes"] = (
                record.steps.get("babbling_episodes", 0) + self.babbling_episodes
            )
            record.engines["babbling"] = "python" if compiled is None else "compiled"
        return model

    def _babble_python(self, seed: int) -> tuple[TransitionModel, int, int, dict[str, int]]:
        """Babbling on the ``OptionsWrapper`` (the reference): model, primitive steps,
        decisions and event counts."""
        wrapper = OptionsWrapper(
            self.env,
            self.options,
            gamma=self.gamma,
            max_option_steps=self.max_option_steps,
            indexer=self.indexer,  # one table for every phase (a growing Box table)
        )
        rng = _babbling_rng(seed)
        model = TransitionModel(None if self.indexer.growing else self._n_states())
        masks = wrapper.mask_table(copy=False)
        avail = None if masks is None else PerState(lambda s: np.flatnonzero(masks[s]).tolist())
        index = self.indexer.index
        events: dict[str, int] = {}
        prims = decisions = 0
        obs, _ = wrapper.reset(seed=seed)
        wrapper.action_space.seed(seed)
        for _ep in range(self.babbling_episodes):
            s = index(obs)
            for _t in range(self.babbling_episode_steps):
                acts = (
                    avail[s]
                    if avail is not None
                    else np.flatnonzero(wrapper.action_masks()).tolist()
                )
                a = acts[int(rng.integers(len(acts)))]
                obs, _, term, trunc, info = wrapper.step(a)
                s2 = index(obs)
                model.update(s, s2, a)
                prims += info["option_steps"]
                decisions += 1
                for ev in info.get("option_events", ()) or ():  # every primitive step's
                    events[ev] = events.get(ev, 0) + 1
                s = s2
                if term or trunc:
                    break
            obs, _ = wrapper.reset()
        return model, prims, decisions, events

    def motivate(self, model: TransitionModel, record: IterationRecord | None = None) -> int | None:
        """The motivating phase: the subgoal rule on the babbling model; a subgoal or ``None``.

        Everything is computed on the states seen (left or entered), never on all states. With
        the default ``subgoal_rule="smile"``: ``rho`` (local measure), ``I`` (Eq. 2), ``argmax I``
        over the candidates, or ``None`` when ``I`` is flat.
        """
        idx = model.states()
        Psub = model.matrix(idx)
        out_sub = model.out_counts(idx)
        context: dict[str, Any] = {}
        if self.local_interest not in ("smile", "entropy"):  # controllability and custom ones
            context["action_matrices"] = model.action_matrices(self.options.n_actions, idx)
        rule_name = self.subgoal_rule if isinstance(self.subgoal_rule, str) else _CUSTOM
        primitive_P = None
        if rule_name in ("eigenoptions", _CUSTOM) and idx.size:
            mats = model.action_matrices(self.options.n_actions, idx)[: self.options.n_primitive]
            primitive_P = mats[0]
            for Pa in mats[1:]:
                primitive_P = primitive_P + Pa
        pos = {int(s): i for i, s in enumerate(idx)}
        known = [pos[s] for s in self.options.subgoals if s in pos]
        it = len(self.options) if record is None else record.iteration
        attempt = 0 if record is None else record.repeated_babbling
        solver = select_solver(Psub)
        ctx = DiscoveryContext(
            P=Psub,
            counts=out_sub,
            candidates=out_sub >= self.min_visits,
            states=idx,
            known_subgoals=tuple(known) if self.exclude_known_subgoals else (),
            gamma=self.interest_gamma,
            min_prominence=self.min_prominence,
            local_interest=self.local_interest,
            interest_context=context,
            solver=solver,
            primitive_P=primitive_P,
            rng=np.random.default_rng(self._seed(it, "motivating", attempt)),
            env=self.env,
        )
        result = get_subgoal_rule(self.subgoal_rule)(ctx)
        local = result.subgoal
        if local is not None and not (0 <= int(local) < idx.size):
            raise ValueError(
                f"subgoal_rule {rule_name!r} returned subgoal {local!r}, not a position in "
                f"ctx.states (0 <= position < {idx.size})"
            )
        subgoal = None if local is None else int(idx[int(local)])
        if record is not None:
            record.subgoal_rule = rule_name
            record.n_states = max(record.n_states, self._n_states(), model.n_states)
            record.visited_states = idx.tolist()
            record.visited_counts = out_sub.astype(np.int64).tolist()
            scores = None if result.scores is None else np.asarray(result.scores, float)
            if rule_name == "smile":
                assert scores is not None and result.local_interest is not None
                record.visited_local_interest = np.asarray(result.local_interest).tolist()
                record.visited_interest = scores.tolist()
                record.interest_solver = solver
            else:
                record.visited_local_interest = []
                record.visited_interest = []
                record.interest_solver = ""
                record.visited_rule_scores = (
                    [] if scores is None else [None if np.isnan(v) else float(v) for v in scores]
                )
            record.prominence = result.choice.prominence
            record.subgoal = subgoal
            if scores is not None and np.isfinite(scores).any():
                record.argmax_state = int(
                    idx[int(np.argmax(np.where(np.isnan(scores), -np.inf, scores)))]
                )
            else:
                record.argmax_state = subgoal
        return subgoal

    def acquire(self, subgoal: int, seed: int, record: IterationRecord | None = None) -> Option:
        """Skill acquisition: learn an option over ``O^{k-1}`` that reaches ``subgoal``.

        The skill learner learns the option (on the compiled engine where it and the env can,
        see ``engine``); this sets its initiation set (from the decision visits of the
        acquisition, by ``initiation_rule``), name and meta.
        """
        compiled = None
        if getattr(self.skill_learner, "engine_acquisition", False):
            compiled = self._engine_options("acquisition")
        task = SkillTask(
            self.env,
            self.options,
            self.indexer,
            subgoal,
            self.acquisition_settings,
            engine=None if compiled is None else compiled[0],
        )
        skill = self.skill_learner.acquire(task, seed)
        if not isinstance(skill, AcquiredSkill):
            raise TypeError(
                f"{type(self.skill_learner).__name__}.acquire must return a "
                f"smile_sb3.skills.AcquiredSkill, got {type(skill).__name__}"
            )
        option, counts, steps = skill.option, skill.visit_counts, skill.steps
        counts = (
            counts[: option.n_states]
            if counts.size >= option.n_states
            else np.pad(counts, (0, option.n_states - counts.size))
        )
        if option.termination is not None:
            # an option may not start where it would stop at once
            counts = np.where(option.termination[: counts.size], 0, counts)
        option.initiation = self._initiation_set(counts, subgoal)
        if self.initiation_rule == "reaching":
            option.initiation &= self.reaches_on_model(option)
        option.name = f"o{len(self.options) + 1}_to_{subgoal}"
        option.meta.update(
            {"iteration": len(self.options), "learner": type(self.skill_learner).__name__}
        )
        if record is not None:
            record.steps["acquisition_primitive"] = int(steps.get("primitive", 0))
            record.steps["acquisition_decisions"] = int(steps.get("decisions", 0))
            record.steps["acquisition_episodes"] = int(steps.get("episodes", 0))
            record.steps["acquisition_reached"] = int(steps.get("reached", 0))
            record.initiation_size = int(option.initiation.sum())
            record.engines["acquisition"] = getattr(skill, "engine", "python")
        useless = []
        if not option.initiation.any():
            useless.append("its initiation set is empty (it can start nowhere)")
        if "reached" in steps and int(steps["reached"]) == 0:
            useless.append(
                f"its subgoal was reached in 0 of {int(steps.get('episodes', 0))} acquisition "
                "episodes"
            )
        if useless:
            message = (
                f"SMILe: skill {len(self.options)} (subgoal {subgoal}) may be useless: "
                f"{'; '.join(useless)}; it is kept (raise acquisition_episodes, or the babbling "
                "budgets)"
            )
            warnings.warn(message, UserWarning, stacklevel=3)
            if record is not None:
                record.warnings.append(message)
        return option

    def reaches_on_model(
        self, option: Option, model: TransitionModel | None = None, threshold: float = 0.5
    ) -> np.ndarray:
        """The states from which ``option`` reaches its subgoal, on the estimated dynamics of
        ``model``, within ``acquisition_episode_steps`` primitive steps with probability at
        least ``threshold`` (``initiation_rule="reaching"``).

        The estimate ``P[s, a, s']`` is the share of the primitive decisions ``(s, a)`` of the
        babbling that led to ``s'`` (an ``(s, a)`` never tried stays in ``s``); the option runs
        on it as the wrapper runs it (an earlier option it picks runs until it terminates), by
        :func:`smile_sb3.option_models.one_option_model`. A state where the greedy policy loops,
        stops elsewhere (a learned termination state) or takes longer than an acquisition
        episode on most runs is left out. No environment step is taken; memory: the
        transitions seen, plus an ``n_states x n_states`` table of where the option stops.

        Args:
            option: the option (its policy may pick the options of ``self.options``).
            model: the transition model; default the latest babbling model.
            threshold: the least probability of reaching the subgoal in time.

        Returns:
            a bool mask over the option's states (``False`` at the subgoal; all ``False``
            without a model).
        """
        model = self.model if model is None else model
        n = option.n_states
        if model is None:
            return np.zeros(n, dtype=bool)
        n_prim = self.options.n_primitive
        counts: dict[tuple[int, int], dict[int, int]] = {}
        for (s, a, s2), c in model.action_counts.items():
            if a < n_prim and s < n and s2 < n:
                counts.setdefault((s, a), {})[s2] = c
        rows = {}
        for key, nxt in counts.items():
            ids = np.array(sorted(nxt), dtype=np.int64)  # in id order, as a dense row
            w = np.array([nxt[i] for i in ids.tolist()], dtype=np.float64)
            rows[key] = (ids, w / w.sum())
        P = SparseDynamics(n, n_prim, rows)  # an (s, a) never tried stays in s
        starts = np.ones(n, dtype=bool)
        if 0 <= option.subgoal < n:
            starts[option.subgoal] = False
        m = one_option_model(
            P,
            [*self.options, option],
            len(self.options),
            starts,
            n_prim,
            self.acquisition_episode_steps,
            1e-9,
        )
        return starts & (m.termination[:, option.subgoal] >= threshold)

    def _initiation_set(self, counts: np.ndarray, subgoal: int) -> np.ndarray:
        """The initiation set from the acquisition visit counts, by ``initiation_rule``.

        ``"most_visited"`` (the paper's suggestion): the most-visited states covering
        ``initiation_coverage`` of the visits; ``"all"``: every state but the subgoal.
        """
        if callable(self.initiation_rule):
            mask = np.asarray(self.initiation_rule(counts.copy(), subgoal), dtype=bool)
            if mask.shape != counts.shape:
                raise ValueError(
                    f"initiation_rule returned a mask of shape {mask.shape}, expected "
                    f"{counts.shape}"
                )
            return mask
        if self.initiation_rule == "all":
            mask = np.ones(counts.shape, dtype=bool)
            if 0 <= subgoal < mask.size:
                mask[subgoal] = False
            return mask
        init = np.zeros(counts.size, dtype=bool)
        nz = np.flatnonzero(counts > 0)  # the states visited, in id order (the others never join)
        nz = nz[nz != subgoal]
        c = counts[nz].astype(np.float64)
        total = c.sum()
        if total <= 0:
            return init
        order = np.argsort(-c, kind="stable")
        cum = np.cumsum(c[order])
        k = int(np.searchsorted(cum, self.initiation_coverage * total - 1e-9)) + 1
        init[nz[order[:k]]] = True
        return init

    # --- the loop ------------------------------------------------------------------------
    def develop(
        self,
        n_skills: int | None,
        callback: DevelopmentCallback | Sequence[DevelopmentCallback] | None = None,
        progress_bar: bool = False,
        max_skills: int = 100,
    ) -> OptionSet:
        """Run Algorithm 1 until ``len(self.options) == n_skills`` (or until flat).

        Args:
            n_skills: total number of skills wanted (already developed ones count); ``None``
                develops until the interest function flattens (``max_repeated_babbling``
                babbling phases in a row find nothing interesting) or ``max_skills`` is reached.
            callback: development callback(s), one hook per phase.
            progress_bar: show a progress bar.
            max_skills: bound for ``n_skills=None``: in some worlds the interest never
                flattens under the default ``min_prominence`` (a warning says so).

        Returns:
            the option set ``O^K`` (also ``self.options``).
        """
        if n_skills is not None and (isinstance(n_skills, bool) or int(n_skills) < 0):
            raise ValueError(f"n_skills must be a non-negative int or None, got {n_skills!r}")
        if isinstance(max_skills, bool) or int(max_skills) < 1:
            raise ValueError(f"max_skills must be a positive int, got {max_skills!r}")
        cbs: list[DevelopmentCallback] = []
        if isinstance(callback, DevelopmentCallback):
            cbs.append(callback)
        elif callback is not None:
            if not isinstance(callback, Sequence) or not all(
                isinstance(c, DevelopmentCallback) for c in callback
            ):
                raise TypeError(
                    "callback must be a smile_sb3.callbacks.DevelopmentCallback or a list of them "
                    f"(SB3 callbacks are for learners, not for SMILe.develop), got {callback!r}"
                )
            cbs.extend(callback)
        if progress_bar:
            cbs.append(DevelopmentProgressBar())
        cb = DevelopmentCallbackList(cbs)
        cb.on_development_start(self, n_skills)
        self.flattened = False
        try:
            while n_skills is None or len(self.options) < n_skills:
                if n_skills is None and len(self.options) >= max_skills:
                    warnings.warn(
                        f"SMILe: the interest function has not flattened after {max_skills} "
                        "skills; stopping (raise min_prominence or max_skills)",
                        stacklevel=2,
                    )
                    break
                it = len(self.options)
                rec = IterationRecord(iteration=it)
                subgoal = None
                for attempt in range(self.max_repeated_babbling + 1):
                    t0 = time.perf_counter()
                    self.model = self.babble(self._seed(it, "babbling", attempt), rec)
                    rec.babbling_phases = attempt + 1
                    rec.repeated_babbling = attempt
                    rec.seconds["babbling"] = rec.seconds.get("babbling", 0.0) + (
                        time.perf_counter() - t0
                    )
                    cb.on_babbling_end(self, rec)
                    t0 = time.perf_counter()
                    subgoal = self.motivate(self.model, rec)
                    rec.seconds["motivating"] = rec.seconds.get("motivating", 0.0) + (
                        time.perf_counter() - t0
                    )
                    cb.on_motivating_end(self, rec)
                    if subgoal is not None:
                        break
                if subgoal is None:
                    self.flattened = True
                    self.records.append(rec)
                    if n_skills is not None:
                        warnings.warn(
                            f"SMILe: the interest function is flat after {rec.babbling_phases} "
                            f"babbling phases; stopping with {len(self.options)} of {n_skills} "
                            "skills (lower min_prominence to go on)",
                            stacklevel=2,
                        )
                    cb.on_iteration_end(self, rec)
                    break
                t0 = time.perf_counter()
                option = self.acquire(subgoal, self._seed(it, "acquisition", 0), rec)
                rec.seconds["acquisition"] = time.perf_counter() - t0
                self.options.add(option)
                self.options.indexer = self.indexer.signature()
                self.records.append(rec)
                cb.on_acquisition_end(self, rec, option)
                if self.checkpoint_dir is not None:
                    self.save_checkpoint(self.checkpoint_dir)
                if cb.on_iteration_end(self, rec) is False:
                    break
        finally:
            cb.on_development_end(self)
        return self.options

    # --- checkpoints ---------------------------------------------------------------------
    def save_checkpoint(self, directory: str | os.PathLike[str]) -> Path:
        """Write ``directory/checkpoint.zip`` atomically: config, options and records."""
        d = Path(directory)
        buf = io.BytesIO()
        state = {
            "version": CHECKPOINT_VERSION,
            "config": self.get_config(),
            "records": [r.to_dict() for r in self.records],
            "indexer": self.indexer.signature(),
        }
        if self.run_info:
            state["run"] = self.run_info
        date = (1980, 1, 1, 0, 0, 0)
        deflate = zipfile.ZIP_DEFLATED  # a ZipInfo member is stored unless told otherwise
        with zipfile.ZipFile(buf, "w", compression=deflate) as zf:
            state_json = json.dumps(state, sort_keys=True)
            zf.writestr(zipfile.ZipInfo("state.json", date), state_json, compress_type=deflate)
            zf.writestr(zipfile.ZipInfo("options.zip", date), self.options.to_bytes(), deflate)
        path = d / "checkpoint.zip"
        atomic_write_bytes(path, buf.getvalue())
        return path

    @classmethod
    def resume(
        cls,
        checkpoint: str | os.PathLike[str],
        env: gym.Env[Any, Any],
        **overrides: Any,
    ) -> SMILe:
        """Recreate an agent from a checkpoint (a file or the folder holding ``checkpoint.zip``).

        The agent continues exactly where the checkpoint was taken: :meth:`develop` with the
        same ``n_skills`` then gives the same options as an uninterrupted run.
        """
        p = Path(checkpoint)
        if p.is_dir():
            p = p / "checkpoint.zip"
        state, opt_bytes = read_checkpoint(p)
        cfg = dict(state["config"])
        seed = cfg.pop("seed")
        learner = cfg.pop("skill_learner", "tabular")
        cfg.setdefault("option_termination", "subgoal")  # checkpoints from before the field
        cfg.setdefault("engine", "python")  # checkpoints from before the engine developed
        if cfg.pop("world", None) == _CUSTOM and "world" not in overrides:
            raise ValueError(
                f"checkpoint {p} was made with a world given to SMILe (not saved): pass "
                "world=... to SMILe.resume"
            )
        if learner == _CUSTOM and "skill_learner" not in overrides:
            raise ValueError(
                f"checkpoint {p} was made with a skill learner other than the tabular one (not "
                "saved): pass skill_learner=... to SMILe.resume (the CLI: --learner)"
            )
        if "seed" in overrides:
            raise ValueError(
                "seed cannot be overridden on resume: the checkpoint's seed is what makes the "
                "resumed run equal to an uninterrupted one"
            )
        cfg.update(overrides)
        for key in ("local_interest", "initiation_rule", "subgoal_rule"):
            if cfg.get(key) == _CUSTOM:
                raise ValueError(
                    f"checkpoint {p} was made with a custom {key} (a callable, not saved): "
                    f"pass {key}=... to SMILe.resume"
                )
        cfg.setdefault("checkpoint_dir", p.parent)
        agent = cls(env, seed=seed, **cfg)
        if agent.indexer.growing:
            agent.indexer.load_table(state["indexer"].get("table", []))
        options = OptionSet.from_bytes(opt_bytes, source=str(p))
        options.check_env(env, source=f"checkpoint {p}")
        agent.options = OptionSet(
            options.n_primitive,
            options.n_states,
            agent.indexer.signature(),
            list(options),
            agent.options.env_id,
            agent.options.env_kwargs,
        )
        agent.records = [IterationRecord.from_dict(r) for r in state["records"]]
        agent.run_info = dict(state.get("run") or {})
        return agent

    def records_json(self) -> list[dict[str, Any]]:
        """The records as JSON-able dicts."""
        return [r.to_dict() for r in self.records]


def read_checkpoint(path: str | os.PathLike[str]) -> tuple[dict[str, Any], bytes]:
    """The ``state.json`` (a dict) and ``options.zip`` (bytes) of a checkpoint file.

    Its members are bounded in number and size (:class:`smile_sb3.options.BoundedZip`).

    Raises:
        FileNotFoundError: no such file.
        OptionsFileError: corrupt, truncated, too large, or of another version.
    """
    from smile_sb3.options import BoundedZip

    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"no checkpoint at {path}")
    try:
        with BoundedZip(p, f"checkpoint {p}") as zf:
            state = json.loads(zf.read("state.json"))
            opt_bytes = zf.read("options.zip")
    except OptionsFileError:
        raise
    except (zipfile.BadZipFile, KeyError, ValueError, OSError) as exc:
        raise OptionsFileError(f"checkpoint {p} is corrupt or truncated ({exc})") from exc
    if not isinstance(state, dict) or state.get("version") != CHECKPOINT_VERSION:
        version = state.get("version") if isinstance(state, dict) else None
        raise OptionsFileError(
            f"checkpoint {p} has version {version}, expected {CHECKPOINT_VERSION}"
        )
    return state, opt_bytes
