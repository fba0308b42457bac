"""The experiments' ``engine`` covers development too (issue 19, part 3).

``engine="compiled"`` (the default) develops with ``SMILe(engine="auto")``: babbling and skill
acquisition on the compiled engine, the Random options' acquisition too, and the uniform-start
side experiment from a uniform-start world; ``engine="python"`` develops on the wrappers
(``SMILe(engine="python")``, the streams of the committed results of before). ``results.json``
records which engine each stage used.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from smile_sb3.envs import FourRoomEnv
from smile_sb3.experiments.four_room import FourRoomConfig
from smile_sb3.experiments.protocol import (
    acquire_in_sequence,
    dev_env,
    develop_random,
    develop_smile,
    development_engines,
    uniform_start_world,
)
from smile_sb3.experiments.runner import task_seed
from smile_sb3.experiments.settings import (
    KEY_DEV_SMILE,
    ProtocolSettings,
    development_engine_argument,
)
from smile_sb3.smile import SMILe

TINY = dict(babbling_episodes=3, acquisition_episodes=5, skills=2, map="10x10")


def test_the_experiments_engine_is_smiles_engine_in_development() -> None:
    assert FourRoomConfig().smile_arguments()["engine"] == "auto"
    assert FourRoomConfig(engine="python").smile_arguments()["engine"] == "python"
    assert ProtocolSettings().smile_arguments()["engine"] == "auto"  # no engine field: compiled
    assert FourRoomConfig(smile_kwargs={"engine": "python"}).smile_arguments()["engine"] == "python"
    with pytest.raises(ValueError, match="engine must be one of compiled, python, got 'numba'"):
        development_engine_argument("numba")


@pytest.mark.filterwarnings("ignore:SMILe. the interest function is flat")  # tiny budgets
def test_each_development_phase_runs_on_the_configured_engine() -> None:
    cfg = FourRoomConfig(**TINY)  # type: ignore[arg-type]
    py = dataclasses.replace(cfg, engine="python")
    comp = develop_smile(cfg, 0)
    ref = develop_smile(py, 0)
    assert comp["engines"] == {"acquisition": "compiled", "babbling": "compiled", "reason": None}
    assert ref["engines"] == {"acquisition": "python", "babbling": "python", "reason": None}
    assert develop_random(cfg, 0)["engines"] == {"acquisition": "compiled", "reason": None}
    assert develop_random(py, 0)["engines"] == {"acquisition": "python", "reason": None}
    # engine="python" is SMILe's Python path with the development seed: the same bytes
    agent = SMILe(
        dev_env(py),
        seed=task_seed(py.seed, KEY_DEV_SMILE, 0),
        **{**py.smile_arguments(), "engine": "python"},
    )
    assert agent.develop(py.skills).to_bytes().hex() == ref["options"]
    # the two engines draw different random numbers: other option bytes, same kind of options
    assert comp["options"] != ref["options"]
    assert len(comp["subgoals"]) == len(ref["subgoals"]) == 2
    stage = development_engines("compiled", [comp, develop_random(py, 0)])
    assert stage["used"] == "mixed"
    assert stage["phases"] == {"acquisition": "mixed", "babbling": "compiled"}


def test_development_engines_summary_and_message(capsys) -> None:
    runs = [{"engines": {"babbling": "python", "acquisition": "python", "reason": "why"}}]
    got = development_engines("compiled", runs, "demo")
    assert got == {
        "requested": "compiled",
        "used": "python",
        "phases": {"acquisition": "python", "babbling": "python"},
        "reason": "why",
    }
    assert capsys.readouterr().err.startswith("demo: development ran (partly) on the Python path")
    assert development_engines("python", runs, "demo")["used"] == "python"
    assert capsys.readouterr().err == ""  # asked for and got: nothing to say
    assert development_engines("compiled", [])["used"] is None


def test_uniform_start_world_is_the_uniform_start_env() -> None:
    cfg = ProtocolSettings(map="10x10")
    world = uniform_start_world(cfg)
    env = FourRoomEnv("10x10")
    assert world.n_states == env.n_states
    np.testing.assert_allclose(world.start, np.full(env.n_states, 1 / env.n_states))
    assert world.start_states.tolist() == list(range(env.n_states))
    np.testing.assert_array_equal(world.csr().toarray(), env.transition_matrix().reshape(
        env.n_states * 4, env.n_states
    ))  # fmt: skip
    # the Python path's uniform start draws the same distribution (_UniformStart)
    wrapped = dev_env(cfg, uniform_start=True)
    starts = [int(wrapped.reset(seed=s)[0]) for s in range(2000)]
    counts = np.bincount(starts, minlength=env.n_states)
    assert counts.min() > 0 and counts.max() < 2000 / env.n_states * 2.2


def test_uniform_start_acquisition_runs_compiled_with_the_python_paths_distribution() -> None:
    """Acquisition from a uniform start on the engine (the given world) against the Python path
    (the wrapper): the mean primitive steps of a short acquisition agree within 4 standard
    errors, and both differ from the acquisition from the corner start (so the start matters
    and the engine's world carries it)."""
    # a subgoal in the room across from the start corner, no start walk: the start decides
    base = dict(map="10x10", acquisition_episodes=2, acquisition_start_walk=0)
    env = FourRoomEnv("10x10")
    far = int(np.argmax([abs(r) + abs(c) for r, c in (env.cell(s) for s in range(env.n_states))]))

    def steps(engine: str, start: str, n: int) -> np.ndarray:
        cfg = FourRoomConfig(**base, engine=engine, acquisition_start=start)  # type: ignore[arg-type]
        out = []
        for dev in range(n):
            agent, k = acquire_in_sequence(cfg, [far], 99, dev)
            assert agent.records[0].engines == {"acquisition": engine}
            out.append(k)
        return np.asarray(out, dtype=np.float64)

    uni_c, uni_p = steps("compiled", "uniform", 300), steps("python", "uniform", 300)
    corner_c = steps("compiled", "reset", 300)
    se = np.sqrt(uni_c.var() / uni_c.size + uni_p.var() / uni_p.size)
    assert abs(uni_c.mean() - uni_p.mean()) < 4 * se
    se_corner = np.sqrt(uni_c.var() / uni_c.size + corner_c.var() / corner_c.size)
    assert corner_c.mean() - uni_c.mean() > 4 * se_corner
