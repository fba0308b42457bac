"""SMILe's development on the compiled engine against the Python path (the reference).

Exact where nothing is random: babbling replayed decision by decision through the
``OptionsWrapper`` (options nested, cut by the cap and the episode's end, the events of every
primitive step), skill acquisition on a deterministic world with no exploration, no start walk and
``tie_break="first"`` (the option, the visit counts, the step counts; with and without the
learner's flags). The same distributions otherwise: per-run statistics of whole developments
(subgoal frequencies, interest vectors, steps per phase) compared by two-sample tests, each test
function at a total false-alarm rate of 1e-3 (Bonferroni over its tests; fixed seeds, so
reproducible), and the same battery shown to reject a slightly different development (power).
"""

from __future__ import annotations

import json
import zipfile
from collections import Counter
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.wrappers import TimeLimit
from scipy import stats
from test_engine import four_room_options

import smile_sb3
from smile_sb3 import Option, OptionSet, OptionsWrapper, SMILe
from smile_sb3.cli import main
from smile_sb3.engine import EngineEnv, OptionArrays, TabularWorld, WorldDescriptionError, tabulate
from smile_sb3.engine.development import babble
from smile_sb3.envs import FourRoomEnv, PlayworldEnv
from smile_sb3.model import TransitionModel
from smile_sb3.skills import AcquisitionSettings, SkillTask, TabularSkillLearner
from smile_sb3.spaces import StateIndexer

ALPHA = 1e-3  # total false-alarm rate of each statistical test function


def _records(agent: SMILe) -> list[dict[str, Any]]:
    out = agent.records_json()
    for r in out:
        r.pop("seconds")
    return out


# --- exact: babbling, replayed through the wrapper -------------------------------------------
def _replay(env: gym.Env[Any, Any], options: OptionSet | None, res: Any, max_option_steps: int,
            start: Any = None) -> tuple[TransitionModel, dict[str, int], list[int]]:
    """Take the engine's decisions on the OptionsWrapper: each must reach the logged state."""
    wrapper = OptionsWrapper(env, options, max_option_steps=max_option_steps)
    ix = wrapper.indexer
    model = TransitionModel(ix.n_states)
    events: Counter[str] = Counter()
    lengths = []
    i = 0
    for ep, n_dec in enumerate(res.episode_decisions.tolist()):
        obs, _ = wrapper.reset(seed=ep, options=None if start is None else start(res.log[i, 0]))
        steps = 0
        for d in range(n_dec):
            s, a, s2, _ = res.log[i].tolist()
            assert ix.index(obs) == s, (ep, d)
            obs, _, term, trunc, info = wrapper.step(a)
            assert ix.index(obs) == s2, (ep, d, a)
            model.update(s, s2, a)
            events.update(info.get("option_events", ()))  # every primitive step's
            steps += info["option_steps"]
            i += 1
            assert not (term or trunc) or d == n_dec - 1  # the episode ends where the log does
        lengths.append(steps)
    assert i == len(res.log)
    return model, dict(events), lengths


@pytest.mark.parametrize("cap", [7, 1000])
def test_babbling_on_the_engine_is_the_wrappers_decision_by_decision(cap: int) -> None:
    env = TimeLimit(FourRoomEnv("10x10", failure_prob=0.0), 60)  # truncation inside options
    opts = four_room_options()
    eng = EngineEnv.of(env)
    assert eng.step_cap == 60
    arrays = OptionArrays(opts, eng.world.n_observations, 4)
    res = babble(eng, arrays, seed=5, episodes=12, episode_steps=30, max_option_steps=cap)
    assert (res.episode_decisions == 30).any() and (res.episode_lengths == 60).any()  # both ends
    assert (res.log[:, 1] >= 4).sum() > 20 and (res.log[:, 1] == 6).any()  # options, nested too
    model, _, lengths = _replay(env, opts, res, cap)
    assert lengths == res.episode_lengths.tolist()
    assert res.primitive_steps == sum(lengths) and res.decisions == len(res.log)
    assert model.counts == res.model.counts and model.action_counts == res.model.action_counts
    for m in (model, res.model):  # the motivating phase reads these
        assert np.array_equal(m.states(), res.model.states())
    assert (res.model.matrix() != model.matrix()).nnz == 0


def test_babbling_counts_the_events_of_every_primitive_step_as_the_wrapper_reports() -> None:
    env = PlayworldEnv(dark_failure_prob=0.0)  # deterministic; the start is drawn at reset
    world = TabularWorld.from_env(env)
    ix = StateIndexer(env.observation_space)
    n = ix.n_states
    # an option that moves ahead up to 5 steps: facing a panel it toggles it at every step
    ahead = Option(np.full(n, 2), subgoal=0, n_actions=3)
    opts = OptionSet(3, n, options=[ahead])
    eng = EngineEnv.of(TimeLimit(env, 80))
    res = babble(eng, OptionArrays(opts, n, 3), seed=2, episodes=150, episode_steps=60,
                 max_option_steps=5)

    def start(obs_id: int) -> dict[str, Any]:
        x, y, o, light, _door, charge = ix.observation(obs_id).tolist()
        assert light == 0
        return {"state": [x, y, o, 0, 0, charge]}  # dark at the start: the door is closed

    _, events, _ = _replay(TimeLimit(PlayworldEnv(dark_failure_prob=0.0), 80), opts, res, 5,
                           start)
    assert res.events == dict(sorted(events.items()))
    assert res.events.get("light_on", 0) > 5 and res.events.get("light_off", 0) > 5
    assert world.event_names  # the Playworld describes its events


# --- exact: the Python path drawing the engine's random numbers --------------------------------
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)


def splitmix_uniforms(seed: int, n: int, skip: int = 0) -> np.ndarray:
    """Draws ``skip .. skip + n - 1`` of the engine's stream for ``seed`` (SplitMix64)."""
    with np.errstate(over="ignore"):
        st = np.uint64(seed % (1 << 64)) + _GOLDEN * np.arange(
            skip + 1, skip + n + 1, dtype=np.uint64
        )
        z = (st ^ (st >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        z = z ^ (z >> np.uint64(31))
    return (z >> np.uint64(11)).astype(np.float64) / 9007199254740992.0


def test_the_test_stream_is_splitmix64() -> None:
    """Against SplitMix64 written out on Python ints (Steele, Lea & Flood 2014), with the
    kernel's constants; the aligned tests below then show it is the engine's stream."""
    from smile_sb3.engine import kernels

    mask, st, want = (1 << 64) - 1, 12345, []
    for _ in range(5):
        st = (st + int(kernels._GOLDEN)) & mask
        z = ((st ^ (st >> 30)) * int(kernels._MIX1)) & mask
        z = ((z ^ (z >> 27)) * int(kernels._MIX2)) & mask
        want.append((z ^ (z >> 31)) >> 11)
    assert splitmix_uniforms(12345, 3, skip=2).tolist() == [w / 2**53 for w in want[2:]]


class EngineUniforms:
    """``OptionQLearning``'s uniform numbers (two per decision) taken from the engine's stream."""

    def __init__(self, seed: int) -> None:
        self.seed = int(seed)
        self.drawn = 0
        self.buf: list[float] = []
        self.i = 0

    def refill(self) -> None:
        self.buf = splitmix_uniforms(self.seed, 8192, self.drawn).tolist()
        self.drawn += 8192
        self.i = 0


class EngineChoices:
    """The Python babbling's generator: ``integers(n)`` takes the engine's two draws of a
    decision (``x``, then ``y``) and returns ``int(y * n)``, the engine's uniform choice."""

    def __init__(self, seed: int) -> None:
        self.u = EngineUniforms(seed)

    def integers(self, n: int) -> int:
        u = self.u
        if u.i >= len(u.buf) - 1:
            u.refill()
        y = u.buf[u.i + 1]
        u.i += 2
        return int(y * n)


@pytest.fixture
def aligned(monkeypatch: pytest.MonkeyPatch) -> None:
    """The Python path's learner and babbling draw the engine's numbers (the worlds of these
    tests are deterministic and have one start, and there is no start walk, so these are the
    engine's only draws)."""
    import smile_sb3.skills.tabular as tabular_skills
    from smile_sb3.tabular import OptionQLearning

    class Aligned(OptionQLearning):
        def __init__(self, *args: Any, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            self._u = EngineUniforms(self.seed)  # type: ignore[assignment, arg-type]

    monkeypatch.setattr(tabular_skills, "OptionQLearning", Aligned)
    monkeypatch.setattr(smile_sb3.smile, "_babbling_rng", EngineChoices)


@pytest.mark.parametrize("termination", ["subgoal", "learned"])
@pytest.mark.parametrize(
    "learner",
    [TabularSkillLearner(), TabularSkillLearner(interrupt=True, intra_option=True,
                                                tie_break="primitives")],
    ids=["paper", "mechanisms"],
)
def test_acquisition_on_the_engine_is_the_python_learners_on_the_same_numbers(
    aligned: None, termination: str, learner: TabularSkillLearner
) -> None:
    env = TimeLimit(FourRoomEnv("10x10", failure_prob=0.0), 25)  # truncation inside options
    opts = four_room_options()
    settings = AcquisitionSettings(
        episodes=60, episode_steps=40, start_walk=0, max_option_steps=7,
        option_termination=termination,
    )
    ix = StateIndexer(env.observation_space)
    for subgoal in (12, 3):
        task = SkillTask(env, opts, ix, subgoal, settings)
        py = learner.acquire(task, seed=3)
        en = learner.acquire(SkillTask(env, opts, ix, subgoal, settings, engine=EngineEnv.of(env)),
                             seed=3)
        assert (py.engine, en.engine) == ("python", "compiled")
        assert py.steps == en.steps
        assert 0 < py.steps["reached"] < py.steps["episodes"]
        assert py.steps["decisions"] < py.steps["primitive"]  # options ran
        assert np.array_equal(py.visit_counts, en.visit_counts)
        assert np.array_equal(py.option.policy, en.option.policy)
        if termination == "learned":
            assert np.array_equal(py.option.termination, en.option.termination)
            assert 0 < en.option.termination.sum() < en.option.n_states
        else:
            assert py.option.termination is en.option.termination is None


def test_a_whole_development_on_the_engine_is_the_python_paths_on_the_same_numbers(
    aligned: None,
) -> None:
    """Babbling, motivating and acquisition, 3 skills: the same records and option file."""

    def run(engine: str) -> tuple[list[dict[str, Any]], bytes]:
        env = TimeLimit(FourRoomEnv(failure_prob=0.0), 300)
        agent = SMILe(env, seed=7, babbling_episodes=6, babbling_episode_steps=200,
                      acquisition_episodes=80, acquisition_start_walk=0, engine=engine)
        options = agent.develop(3)
        records = _records(agent)
        for r in records:
            assert set(r.pop("engines").values()) == {engine}
        return records, options.to_bytes()

    py, en = run("python"), run("compiled")
    steps = py[0][2]["steps"]
    assert len(py[0]) == 3 and steps["babbling_primitive"] > steps["babbling_decisions"]  # options
    assert py == en


def test_smile_on_the_engine_gives_the_same_run_for_the_same_seed() -> None:
    def run(seed: int) -> tuple[list[dict[str, Any]], bytes]:
        agent = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=seed, babbling_episodes=3,
                      acquisition_episodes=30, engine="compiled")
        options = agent.develop(3)
        return _records(agent), options.to_bytes()

    a, b, c = run(4), run(4), run(5)
    assert a == b and a != c
    assert all(r["engines"] == {"babbling": "compiled", "acquisition": "compiled"} for r in a[0])


# --- the same distributions --------------------------------------------------------------------
def _run_stats(engine: str, seed: int, **kw: Any) -> dict[str, Any]:
    env = gym.make("smile_sb3/FourRoom-v0", max_episode_steps=200)
    args: dict[str, Any] = dict(
        babbling_episodes=4, babbling_episode_steps=250, acquisition_episodes=40,
        acquisition_episode_steps=100,
    )
    args.update(kw)
    agent = SMILe(env, seed=seed, engine=engine, **args)
    agent.develop(2)
    r0, r1 = agent.records[:2]
    return {
        "subgoal": r0.subgoal,
        "rho": r0.dense("local_interest")[:104],
        "scalars": [
            len(r0.visited_states),
            float(np.mean(r0.visited_interest)),
            r0.steps["acquisition_primitive"],
            r0.steps["acquisition_decisions"],
            r0.steps["acquisition_reached"],
            r0.initiation_size,
            r1.steps["babbling_decisions"],  # with one option: fewer decisions than steps
            r1.steps["acquisition_primitive"],
            r1.initiation_size,
        ],
    }


def _battery(a: list[dict[str, Any]], b: list[dict[str, Any]]) -> list[float]:
    """p-values: each scalar statistic (Welch), the subgoal frequencies (chi-square on the
    subgoals seen at least 4 times in all, the rest pooled), the mean local-interest vectors
    (a permutation test on their distance)."""
    pvals = []
    sa = np.array([r["scalars"] for r in a], dtype=float)
    sb = np.array([r["scalars"] for r in b], dtype=float)
    for j in range(sa.shape[1]):
        if np.ptp(np.r_[sa[:, j], sb[:, j]]) == 0:
            continue
        pvals.append(float(stats.ttest_ind(sa[:, j], sb[:, j], equal_var=False).pvalue))
    ca = Counter(r["subgoal"] for r in a)
    cb = Counter(r["subgoal"] for r in b)
    common = [g for g in set(ca) | set(cb) if ca[g] + cb[g] >= 4]
    table = [[ca[g] for g in common], [cb[g] for g in common]]
    table[0].append(len(a) - sum(table[0]))
    table[1].append(len(b) - sum(table[1]))
    keep = [k for k in range(len(table[0])) if table[0][k] + table[1][k] > 0]
    if len(keep) > 1:
        pvals.append(float(stats.chi2_contingency(np.array(table)[:, keep])[1]))
    ra = np.array([r["rho"] for r in a])
    rb = np.array([r["rho"] for r in b])
    both = np.r_[ra, rb]
    dist = np.linalg.norm(ra.mean(0) - rb.mean(0))
    rng = np.random.default_rng(0)
    perm = [
        np.linalg.norm(both[p[: len(a)]].mean(0) - both[p[len(a):]].mean(0))
        for p in (rng.permutation(len(both)) for _ in range(2000))
    ]
    pvals.append((1 + sum(d >= dist for d in perm)) / (1 + len(perm)))
    return pvals


@pytest.fixture(scope="module")
def python_runs() -> list[dict[str, Any]]:
    return [_run_stats("python", s) for s in range(40)]


def test_development_on_the_engine_has_the_python_paths_distributions(
    python_runs: list[dict[str, Any]],
) -> None:
    engine_runs = [_run_stats("compiled", 1000 + s) for s in range(40)]
    pvals = _battery(python_runs, engine_runs)
    assert len(pvals) >= 10
    assert min(pvals) > ALPHA / len(pvals), pvals


@pytest.mark.parametrize(
    "change",
    [
        {"acquisition_start_walk": 20},  # a start walk of 20 steps, not 50
        {"max_option_steps": 3},  # options cut after 3 steps
        {"initiation_coverage": 0.8},  # initiation sets of 80% of the visits, not 90%
        {"interest_gamma": 0.8},  # Eq. 2 with another gamma
    ],
)
def test_the_distribution_battery_detects_a_slightly_different_development(
    python_runs: list[dict[str, Any]], change: dict[str, Any]
) -> None:
    """The power of the battery above: each of these changes is rejected at the same rate.
    (It does not see every change: an acquisition learner with exploration 0.4 instead of 0.2
    passes at 40 runs; the learner itself is pinned by the exact tests above.)"""
    changed = [_run_stats("compiled", 2000 + s, **change) for s in range(40)]
    pvals = _battery(python_runs, changed)
    assert min(pvals) < ALPHA / len(pvals), (change, pvals)


def test_babbling_events_on_the_engine_have_the_python_paths_distribution() -> None:
    def counts(engine: str, seed: int) -> list[int]:
        agent = SMILe(gym.make("smile_sb3/Playworld-v0"), seed=seed, babbling_episodes=5,
                      babbling_episode_steps=500, engine=engine)
        rec = smile_sb3.smile.IterationRecord(0)
        agent.babble(seed, rec)
        assert rec.engines["babbling"] == engine
        return [rec.events.get(e, 0) for e in ("light_on", "light_off", "door_open")]

    py = np.array([counts("python", s) for s in range(20)])
    en = np.array([counts("compiled", 100 + s) for s in range(20)])
    assert py[:, 0].sum() > 40 and en[:, 0].sum() > 40
    pvals = [stats.ttest_ind(py[:, j], en[:, j], equal_var=False).pvalue for j in range(3)
             if np.ptp(np.r_[py[:, j], en[:, j]]) > 0]
    assert min(pvals) > ALPHA / len(pvals), pvals


# --- SMILe's choice of engine ------------------------------------------------------------------
class Corridor(gym.Env[int, int]):
    """A deterministic corridor of 6 cells, no P and no description (only tabulate can)."""

    observation_space = spaces.Discrete(6)
    action_space = spaces.Discrete(2)

    def reset(self, *, seed: int | None = None, options: Any = None) -> tuple[int, dict[str, Any]]:
        super().reset(seed=seed)
        self.x = 0
        return 0, {}

    def step(self, a: int) -> tuple[int, float, bool, bool, dict[str, Any]]:
        self.x = min(max(self.x + (1 if a else -1), 0), 5)
        return self.x, 0.0, False, False, {}


class Shifted(gym.ObservationWrapper[Any, Any, Any]):
    """A wrapper the engine does not know."""

    def observation(self, obs: Any) -> Any:
        return obs


def test_auto_uses_the_engine_where_the_env_describes_itself_and_says_why_not() -> None:
    small = {"babbling_episodes": 2, "babbling_episode_steps": 100, "acquisition_episodes": 10}
    lake = SMILe(gym.make("FrozenLake-v1", map_name="8x8"), seed=0, **small)
    lake.develop(1)
    assert lake.records[0].engines == {"babbling": "compiled", "acquisition": "compiled"}
    assert lake.engine_env() is not None and lake.engine_env().world.source == "toy_text"
    corridor = SMILe(TimeLimit(Corridor(), 50), seed=0, **small)
    corridor.develop(1)
    assert corridor.records[0].engines == {"babbling": "python", "acquisition": "python"}
    assert "lacks transition_matrix()" in (corridor.engine_reason or "")
    # the user describes it: tabulate
    given = SMILe(TimeLimit(Corridor(), 50), seed=0, world=tabulate(Corridor()), **small)
    given.develop(1)
    assert given.records[0].engines["babbling"] == "compiled"
    assert given.engine_env().step_cap == 50
    wrapped = SMILe(Shifted(gym.make("FrozenLake-v1")), seed=0, **small)
    assert wrapped.engine_env() is None and "Shifted" in (wrapped.engine_reason or "")
    with pytest.raises(WorldDescriptionError, match="Shifted sits between"):
        SMILe(Shifted(gym.make("FrozenLake-v1")), seed=0, engine="compiled")
    with pytest.raises(WorldDescriptionError, match="lacks transition_matrix"):
        SMILe(Corridor(), engine="compiled")


def test_rl_zoo3s_patched_time_limit_is_a_time_limit() -> None:
    """Importing rl_zoo3 makes gym.make wrap envs in its PatchedTimeLimit (same truncation)."""
    import rl_zoo3.gym_patches  # noqa: F401  (patches gymnasium's TimeLimit)

    env = gym.make("FrozenLake-v1", max_episode_steps=33)
    assert type(env).__name__ == "PatchedTimeLimit"
    assert EngineEnv.of(env).step_cap == 33


def test_bad_engine_arguments_get_clear_errors() -> None:
    env = gym.make("FrozenLake-v1")
    with pytest.raises(ValueError, match="engine must be one of 'auto', 'compiled', 'python'"):
        SMILe(env, engine="numba")
    with pytest.raises(ValueError, match="world= is the compiled engine's description"):
        SMILe(env, engine="python", world=TabularWorld.from_env(env))

    class Other:
        def acquire(self, task: SkillTask, seed: int) -> Any:
            raise NotImplementedError

    with pytest.raises(ValueError, match="engine='compiled' runs skill acquisition"):
        SMILe(env, engine="compiled", skill_learner=Other())  # type: ignore[arg-type]
    with pytest.raises(WorldDescriptionError, match="observation ids"):
        SMILe(env, engine="compiled", world=TabularWorld.from_env(gym.make("CliffWalking-v1")))


class Picky(Option):
    """An option kind the engine cannot lay out as arrays (it overrides ``can_start``)."""

    def __init__(self) -> None:
        super().__init__(np.zeros(16, dtype=np.int64), 5, np.arange(16) % 2 == 0, n_actions=4)

    def can_start(self, state: int) -> bool:
        return state % 2 == 0


def test_options_the_engine_cannot_run_fall_back_under_auto_and_fail_under_compiled() -> None:
    env = gym.make("FrozenLake-v1", is_slippery=False)
    small = {"babbling_episodes": 2, "babbling_episode_steps": 50, "acquisition_episodes": 5}
    agent = SMILe(env, seed=0, **small)
    agent.options.add(Picky())
    agent.develop(2)
    assert agent.records[0].engines == {"babbling": "python", "acquisition": "python"}
    assert "Picky" in (agent.engine_reason or "")
    strict = SMILe(env, seed=0, engine="compiled", **small)
    strict.options.add(Picky())
    with pytest.raises(TypeError, match="engine='compiled' cannot run babbling"):
        strict.develop(2)


def test_a_compiled_run_resumes_into_the_uninterrupted_run_and_old_checkpoints_stay_python(
    tmp_path: Path,
) -> None:
    small = {"babbling_episodes": 3, "acquisition_episodes": 30}
    whole = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=2, **small)
    whole.develop(3)
    part = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=2, checkpoint_dir=tmp_path, **small)
    part.develop(2)
    again = SMILe.resume(tmp_path, gym.make("smile_sb3/FourRoom-v0"))
    assert again.engine == "auto" and again.get_config()["engine"] == "auto"
    again.develop(3)
    assert _records(again) == _records(whole)
    assert again.options.to_bytes() == whole.options.to_bytes()
    # a checkpoint written before the engine developed resumes on the Python path
    ckpt = tmp_path / "checkpoint.zip"
    with zipfile.ZipFile(ckpt) as zf:
        state = json.loads(zf.read("state.json"))
        opts = zf.read("options.zip")
    del state["config"]["engine"], state["config"]["world"]
    old = tmp_path / "old"
    old.mkdir()
    with zipfile.ZipFile(old / "checkpoint.zip", "w") as zf:
        zf.writestr("state.json", json.dumps(state))
        zf.writestr("options.zip", opts)
    assert SMILe.resume(old, gym.make("smile_sb3/FourRoom-v0")).engine == "python"


def test_a_given_world_must_be_given_again_on_resume(tmp_path: Path) -> None:
    small = {"babbling_episodes": 2, "babbling_episode_steps": 100, "acquisition_episodes": 10}
    SMILe(TimeLimit(Corridor(), 50), seed=0, world=tabulate(Corridor()), checkpoint_dir=tmp_path,
          **small).develop(1)
    with pytest.raises(ValueError, match="pass world=... to SMILe.resume"):
        SMILe.resume(tmp_path, TimeLimit(Corridor(), 50))
    agent = SMILe.resume(tmp_path, TimeLimit(Corridor(), 50), world=tabulate(Corridor()))
    assert agent.engine_env() is not None


def test_learner_flags_other_than_the_papers_are_a_custom_learner_in_checkpoints() -> None:
    env = gym.make("FrozenLake-v1")
    assert SMILe(env).get_config()["skill_learner"] == "tabular"
    flagged = SMILe(env, skill_learner=TabularSkillLearner(tie_break="first"))
    assert flagged.get_config()["skill_learner"] == "<custom callable>"
    with pytest.raises(ValueError, match="tie_break"):
        TabularSkillLearner(tie_break="lowest")
    with pytest.raises(TypeError, match="interrupt"):
        TabularSkillLearner(interrupt=1)  # type: ignore[arg-type]


# --- the command line --------------------------------------------------------------------------
def test_develop_engine_flag(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    common = ["--skills", "2", "--babbling-episodes", "3", "--acquisition-episodes", "10",
              "--no-progress"]
    assert main(["develop", "--env", "Taxi-v4", "--out", str(tmp_path / "a"), *common]) == 0
    out = capsys.readouterr().out
    assert "engine: compiled (toy_text world of TaxiEnv: 500 states, step cap 200)" in out
    rec = json.loads((tmp_path / "a" / "records.json").read_text())
    assert rec["config"]["engine"] == "auto"
    assert {r["engines"]["babbling"] for r in rec["records"]} == {"compiled"}
    assert main(["develop", "--env", "Taxi-v4", "--engine", "python",
                 "--out", str(tmp_path / "b"), *common]) == 0
    rec = json.loads((tmp_path / "b" / "records.json").read_text())
    assert {r["engines"]["acquisition"] for r in rec["records"]} == {"python"}
    capsys.readouterr()
    assert main(["develop", "--env", "Blackjack-v1", "--engine", "compiled",
                 "--out", str(tmp_path / "c"), *common]) == 2
    assert "cannot describe itself" in capsys.readouterr().err
    assert main(["develop", "--env", "Blackjack-v1", "--out", str(tmp_path / "d"), "--skills",
                 "1", "--babbling-episodes", "2", "--acquisition-episodes", "3",
                 "--no-progress"]) in (0, 1)
    assert "engine: python (the compiled engine cannot run this env" in capsys.readouterr().out
