"""OptionQLearning: intra-option learning, tie breaking, masks, seeds, save/load, returns."""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
from chain_env import ChainEnv
from stable_baselines3.common.logger import configure

from smile_sb3 import Option, OptionQLearning, OptionSet, OptionsWrapper


def nested_chain() -> OptionsWrapper:
    """Three options on the 6-state chain (actions: 0 left, 1 right, 2 o0, 3 o1, 4 o2)."""
    o0 = Option(np.ones(6, dtype=np.int64), subgoal=2, n_actions=2)  # right to 2
    o1 = Option(np.array([2, 2, 1, 1, 1, 1]), subgoal=4, n_actions=3)  # o0 in 0-1, then right
    o2 = Option(np.zeros(6, dtype=np.int64), subgoal=0, n_actions=4)  # left to 0
    env = ChainEnv(rewards=[0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    return OptionsWrapper(env, OptionSet(2, 6, options=[o0, o1, o2]), gamma=0.5)


def test_one_nested_option_execution_updates_what_the_rule_names() -> None:
    w = nested_chain()
    model = OptionQLearning(w, learning_rate=0.5, exploration_rate=0.0, gamma=0.5, seed=0,
                            intra_option=True, tie_break="first")
    q = np.zeros((6, 5))
    q[0, 3] = 1.0  # o1 is greedy in 0
    q[4] = [0.4, 0.8, 0.0, 100.0, 0.2]  # Q(4, o1) = 100 is masked: 4 is o1's subgoal
    model.q_table = q
    model.learn(1)
    expected = q.copy()
    # o1 from 0: o0 takes 0 -> 1 -> 2 (rewards 1, 2), then right 2 -> 3 -> 4 (rewards 3, 4).
    # step (0, right, 1, 1): primitive, then o0 (continues in 1) and o1 (calls o0 in 0)
    expected[0, 1] = 0.5 * (1 + 0.5 * 0.0)
    expected[0, 2] = 0.5 * (1 + 0.5 * 0.0)
    expected[0, 3] = 1.0 + 0.5 * (1 + 0.5 * 0.0 - 1.0)
    # step (1, right, 2, 2): o0 terminates in 2 (U = max), o1 continues (U = Q(2, o1) = 0)
    expected[1, 1] = 0.5 * 2
    expected[1, 2] = 0.5 * 2
    expected[1, 3] = 0.5 * 2
    # step (2, right, 3, 3): o0 cannot start in 2 (its subgoal): only the primitive and o1
    expected[2, 1] = 0.5 * 3
    expected[2, 3] = 0.5 * 3
    # step (3, right, 4, 4): max over A(4) = 0.8 (not 100); o0 continues in 4 (Q(4, o0) = 0),
    # o1 terminates in 4 (U = 0.8); o2 takes left: untouched everywhere
    expected[3, 1] = 0.5 * (4 + 0.5 * 0.8)
    expected[3, 2] = 0.5 * (4 + 0.5 * 0.0)
    expected[3, 3] = 0.5 * (4 + 0.5 * 0.8)
    # then the SMDP update of the decision: R = 1 + 1 + 0.75 + 0.5, discount 0.5**4
    expected[0, 3] = expected[0, 3] + 0.5 * (3.25 + 0.0625 * 0.8 - expected[0, 3])
    np.testing.assert_allclose(model.q_table, expected, rtol=0, atol=1e-12)
    assert w.record_primitives is True


def test_primitive_decisions_get_the_smdp_update_only() -> None:
    w = nested_chain()
    model = OptionQLearning(w, learning_rate=0.5, exploration_rate=0.0, gamma=0.5, seed=0,
                            intra_option=True, tie_break="first")
    q = np.zeros((6, 5))
    q[0, 1] = 1.0
    model.q_table = q
    model.learn(1)
    expected = q.copy()
    expected[0, 1] = 1.0 + 0.5 * (1.0 - 1.0)  # o0 and o1 also take right in 0: not updated
    np.testing.assert_allclose(model.q_table, expected, atol=1e-12)


def _grid_with_restricted_options() -> OptionsWrapper:
    import gymnasium as gym

    from smile_sb3.envs.four_room import FourRoomEnv

    base = FourRoomEnv("13x13", goal=20)
    n = base.observation_space.n
    rng = np.random.default_rng(3)
    opts = []
    for j, sg in enumerate((10, 40, 70)):
        init = rng.random(n) < 0.5
        pol = rng.integers(0, 4 + j, size=n)
        # earlier options are called only where they can start
        for s in range(n):
            while pol[s] >= 4 and not opts[pol[s] - 4].can_start(s):
                pol[s] = rng.integers(0, 4)
        opts.append(Option(pol, subgoal=sg, initiation=init, n_actions=4 + j))
    env = gym.wrappers.TimeLimit(base, 200)
    return OptionsWrapper(env, OptionSet(4, n, options=opts), gamma=0.9, max_option_steps=20)


@pytest.mark.parametrize("interrupt,intra", [(True, False), (False, True), (True, True)])
def test_masks_never_touched_outside_initiation_sets(interrupt: bool, intra: bool) -> None:
    w = _grid_with_restricted_options()
    model = OptionQLearning(w, gamma=0.9, initial_q=0.25, seed=1, interrupt=interrupt,
                            intra_option=intra, tie_break="primitives")
    model.learn(3000)
    q = model.q_table
    for j, o in enumerate(w.options):
        outside = ~o.initiation
        assert np.all(q[outside, 4 + j] == 0.25), f"option {j} valued outside its I"
        assert np.any(q[o.initiation, 4 + j] != 0.25)  # ... and learned inside


def _one_decision(row: list[float], seed: int, tie_break: str) -> OptionQLearning:
    model = OptionQLearning(nested_chain(), learning_rate=0.5, exploration_rate=0.0, gamma=0.5,
                            seed=seed, interrupt=False, intra_option=False, tie_break=tie_break)
    q = np.zeros((6, 5))
    q[0] = row
    model.q_table = q
    model.learn(1)
    return model


def test_tie_break_primitives_picks_a_tied_primitive() -> None:
    tied = [0.0, 2.0, 2.0, 2.0, 0.0]  # right tied with o0 and o1
    for seed in range(20):
        model = _one_decision(tied, seed, "primitives")
        assert model.num_primitive_steps == 1 and model.q_table[0, 1] == 1.5
    # only options tied: one of them, each sometimes
    chosen = set()
    for seed in range(20):
        model = _one_decision([0.0, 0.0, 4.0, 4.0, 0.0], seed, "primitives")
        chosen.add(int(np.flatnonzero(model.q_table[0] != [0.0, 0.0, 4.0, 4.0, 0.0])[0]))
    assert chosen == {2, 3}
    # "random" draws options among the ties too; "first" takes the lowest id
    assert any(_one_decision(tied, seed, "random").num_primitive_steps > 1 for seed in range(20))
    model = _one_decision(tied, 0, "first")
    assert model.num_primitive_steps == 1 and model.q_table[0, 1] == 1.5
    first = OptionQLearning(nested_chain(), gamma=0.5, seed=0, tie_break="first")
    first.q_table = np.array([tied] + [[0.0] * 5] * 5)
    assert int(first.predict(0, deterministic=True)[0]) == 1


def test_predict_prefers_tied_primitives() -> None:
    model = OptionQLearning(nested_chain(), gamma=0.5, seed=0, tie_break="primitives")
    q = np.zeros((6, 5))
    q[0] = [0.0, 1.0, 1.0, 1.0, 0.0]
    q[1] = [0.0, 0.0, 2.0, 2.0, 0.0]
    model.q_table = q
    acts, _ = model.predict(np.array([0, 1]), deterministic=True)
    assert acts.tolist() == [1, 2]


FLAGS = [(i, o, t) for i in (False, True) for o in (False, True)
         for t in ("random", "primitives", "first")]


@pytest.mark.parametrize("interrupt,intra,tie", FLAGS)
def test_same_seed_same_bytes(tmp_path: Path, interrupt: bool, intra: bool, tie: str) -> None:
    out = []
    for run in range(2):
        model = OptionQLearning(_grid_with_restricted_options(), gamma=0.9, seed=5,
                                interrupt=interrupt, intra_option=intra, tie_break=tie)
        model.learn(1500)
        out.append((model.save(tmp_path / f"m{run}").read_bytes(), model.episode_lengths))
    assert out[0] == out[1]


def test_save_load_round_trips_the_flags(tmp_path: Path) -> None:
    w = nested_chain()
    m = OptionQLearning(w, gamma=0.5, seed=0, interrupt=True, intra_option=True,
                        tie_break="first").learn(200)
    p = m.save(tmp_path / "q")
    m2 = OptionQLearning.load(p, env=nested_chain())
    assert (m2.interrupt, m2.intra_option, m2.tie_break) == (True, True, "first")
    np.testing.assert_array_equal(m.q_table, m2.q_table)
    m3 = OptionQLearning.load(p, env=nested_chain(), tie_break="primitives")
    assert m3.tie_break == "primitives"
    # a file saved before the flags existed loads as the paper's learner
    with zipfile.ZipFile(p) as zf:
        data = json.loads(zf.read("data.json"))
        qb = zf.read("q_table.npy")
    for key in ("interrupt", "intra_option", "tie_break"):
        del data[key]
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        zf.writestr("data.json", json.dumps(data))
        zf.writestr("q_table.npy", qb)
    old = tmp_path / "old.zip"
    old.write_bytes(buf.getvalue())
    m4 = OptionQLearning.load(old, env=nested_chain())
    assert (m4.interrupt, m4.intra_option, m4.tie_break) == (False, False, "random")


def test_bad_flags() -> None:
    w = nested_chain()
    with pytest.raises(TypeError, match="interrupt must be True or False, got 'yes'"):
        OptionQLearning(w, gamma=0.5, interrupt="yes")
    with pytest.raises(TypeError, match="intra_option must be True or False, got 1"):
        OptionQLearning(w, gamma=0.5, intra_option=1)
    with pytest.raises(ValueError, match="tie_break must be one of 'random', 'primitives', "):
        OptionQLearning(w, gamma=0.5, tie_break="options")


def test_episode_returns_are_undiscounted(tmp_path: Path) -> None:
    env = ChainEnv(rewards=[0.0, 1.0, 2.0, 3.0, 4.0, 5.0], terminal=3)
    o = Option(np.ones(6, dtype=np.int64), subgoal=3, n_actions=2)
    w = OptionsWrapper(env, OptionSet(2, 6, options=[o]), gamma=0.5)
    model = OptionQLearning(w, exploration_rate=0.0, gamma=0.5, seed=0, tie_break="first")
    q = np.zeros((6, 3))
    q[0, 2] = 1.0  # the option in 0, then primitives
    q[:, 0] = -1.0
    model.q_table = q
    logger = configure(str(tmp_path), ["csv"])
    model.set_logger(logger)
    model.learn(10, max_episodes=1, log_interval=1)
    logger.close()
    assert model.episode_returns == [6.0]  # 1 + 2 + 3
    assert model.episode_discounted_returns == [pytest.approx(1 + 0.5 * 2 + 0.25 * 3)]
    header, row = (tmp_path / "progress.csv").read_text().splitlines()[:2]
    values = dict(zip(header.split(","), row.split(",")))
    assert float(values["rollout/ep_rew_mean"]) == 6.0
    assert float(values["rollout/ep_disc_rew_mean"]) == pytest.approx(2.75)
    # primitives only: the undiscounted sum of the rewards, over 3 decisions
    plain = OptionQLearning(env, exploration_rate=0.0, gamma=0.5, seed=0, tie_break="first")
    plain.q_table = np.array([[0.0, 1.0]] * 6)
    plain.learn(10, max_episodes=1)
    assert plain.episode_returns == [6.0] and plain.episode_decisions == [3]
    assert plain.episode_discounted_returns == [pytest.approx(2.75)]


def test_intra_option_targets_at_the_episode_end_do_not_bootstrap() -> None:
    env = ChainEnv(rewards=[0.0, 1.0, 2.0, 3.0, 4.0, 5.0], terminal=2)
    o = Option(np.ones(6, dtype=np.int64), subgoal=4, n_actions=2)
    w = OptionsWrapper(env, OptionSet(2, 6, options=[o]), gamma=0.5)
    model = OptionQLearning(w, learning_rate=0.5, exploration_rate=0.0, gamma=0.5, seed=0,
                            intra_option=True, tie_break="first")
    q = np.zeros((6, 3))
    q[0, 2] = 1.0
    q[2] = [5.0, 5.0, 5.0]  # the terminal state's values: never bootstrapped
    model.q_table = q
    model.learn(1)
    expected = q.copy()
    expected[0, 1] = 0.5 * 1  # (0, right, 1, 1): Q(1, .) = 0
    expected[0, 2] = 1.0 + 0.5 * (1 + 0.5 * 0.0 - 1.0)  # o continues in 1
    expected[1, 1] = 0.5 * 2  # (1, right, 2, 2, terminated): target 2
    expected[1, 2] = 0.5 * 2
    expected[0, 2] += 0.5 * (1 + 0.5 * 2 - expected[0, 2])  # SMDP, terminated: R only
    np.testing.assert_allclose(model.q_table, expected, atol=1e-12)
