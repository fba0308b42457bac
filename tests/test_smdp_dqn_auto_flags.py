"""SMDPDQN's automatic option flags: ``interrupt=None`` / ``intra_option=None`` (the defaults).

None turns a flag on for OptionsWrapper envs with at least one option (that the flag can use)
and off otherwise, before the replay buffer is built; explicit values win; saved models keep
their flags, files from before the automatic default included.
"""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from chain_env import ChainEnv
from gymnasium.wrappers import TimeLimit
from stable_baselines3.common.vec_env import DummyVecEnv

from smile_sb3 import Option, OptionSet, OptionsWrapper
from smile_sb3.smdp_dqn import SMDPDQN

GAMMA = 0.9


def chain(n_options: int = 1) -> OptionsWrapper:
    """The 6-state chain with ``n_options`` "right to 4" options (0: primitives only)."""
    opts = [Option(np.ones(6, dtype=np.int64), 4, np.isin(np.arange(6), [0, 1, 2, 3]), 2)]
    base = TimeLimit(ChainEnv(6, [1.0] * 6, terminal=5), max_episode_steps=20)
    return OptionsWrapper(base, OptionSet(2, 6, options=opts[:n_options]), gamma=GAMMA)


class ThreeActions(gym.ActionWrapper[Any, int, int]):
    """The chain without options but with the options env's spaces (action 2 is "right")."""

    def __init__(self) -> None:
        super().__init__(TimeLimit(ChainEnv(6, [1.0] * 6, terminal=5), max_episode_steps=20))
        self.action_space = gym.spaces.Discrete(3)

    def action(self, action: int) -> int:
        return min(int(action), 1)


def model(env: Any, **kwargs: Any) -> SMDPDQN:
    params = {"gamma": GAMMA, "learning_starts": 10, "seed": 0, "device": "cpu"}
    return SMDPDQN("MlpPolicy", env, policy_kwargs={"net_arch": [8]}, **{**params, **kwargs})


def test_none_resolves_on_for_an_options_wrapper_with_options() -> None:
    m = model(DummyVecEnv([chain, chain]))
    assert (m.interrupt, m.intra_option) == (True, True)
    assert m.replay_buffer.n_envs == 1  # type: ignore[union-attr]  # intra_option's layout
    m.learn(60)  # learns with both on: the option's inner steps reach the buffer
    assert m.replay_buffer.size() > 60  # type: ignore[union-attr]


@pytest.mark.parametrize(
    "make_env",
    [lambda: gym.make("FrozenLake-v1", is_slippery=False), lambda: chain(0)],
    ids=["plain-env", "zero-options"],
)
def test_none_resolves_off_without_options(make_env: Any) -> None:
    m = model(DummyVecEnv([make_env, make_env]))
    assert (m.interrupt, m.intra_option) == (False, False)
    assert m.replay_buffer.n_envs == 2  # type: ignore[union-attr]  # SB3's layout
    m.learn(32)  # no error: nothing needs an OptionsWrapper
    assert m.replay_buffer.size() == 16  # type: ignore[union-attr]  # 32 decisions, 2 columns


def test_none_resolves_off_where_the_flag_cannot_work() -> None:
    # An observation-changing wrapper above the OptionsWrapper: explicit True refuses at learn,
    # None leaves both off.
    def above() -> gym.Env[Any, Any]:
        return gym.wrappers.TransformObservation(
            chain(), lambda obs: {"pos": obs}, gym.spaces.Dict({"pos": gym.spaces.Discrete(6)})
        )

    m = SMDPDQN("MultiInputPolicy", above(), gamma=GAMMA, learning_starts=10, device="cpu")
    assert (m.interrupt, m.intra_option) == (False, False)
    m.learn(20)
    # The memory-efficient buffer rules out intra-option transitions only.
    lean = model(
        chain(),
        optimize_memory_usage=True,
        replay_buffer_kwargs={"handle_timeout_termination": False},
    )
    assert (lean.interrupt, lean.intra_option) == (True, False)


def test_explicit_values_win() -> None:
    off = model(chain(), interrupt=False, intra_option=False)
    assert (off.interrupt, off.intra_option) == (False, False)
    assert model(chain(), interrupt=False).intra_option is True
    assert model(chain(), intra_option=False).interrupt is True
    no_options = gym.make("FrozenLake-v1", is_slippery=False)
    for flag in ("interrupt", "intra_option"):
        explicit = model(no_options, **{flag: True})
        assert getattr(explicit, flag) is True
        with pytest.raises(ValueError, match=f"{flag}=True needs smile_sb3.OptionsWrapper"):
            explicit.learn(10)


def test_set_env_re_resolves_an_automatic_interrupt_only() -> None:
    m = model(DummyVecEnv([chain]))
    m.set_env(DummyVecEnv([ThreeActions]))
    assert (m.interrupt, m.intra_option) == (False, True)  # the buffer's layout stays
    m.set_env(DummyVecEnv([chain]))
    assert m.interrupt is True
    explicit = model(DummyVecEnv([chain]), interrupt=False)
    explicit.set_env(DummyVecEnv([chain]))
    assert explicit.interrupt is False


def test_save_load_round_trip(tmp_path: Path) -> None:
    auto = model(DummyVecEnv([chain]))
    auto.learn(30)
    auto.save(tmp_path / "auto")
    loaded = SMDPDQN.load(tmp_path / "auto", env=DummyVecEnv([chain]), device="cpu")
    assert (loaded.interrupt, loaded.intra_option) == (True, True)
    assert loaded.replay_buffer.n_envs == 1  # type: ignore[union-attr]
    loaded.set_env(DummyVecEnv([ThreeActions]))
    assert loaded.interrupt is False  # still automatic after loading
    no_env = SMDPDQN.load(tmp_path / "auto", device="cpu")
    assert (no_env.interrupt, no_env.intra_option) == (True, True)

    model(chain(), interrupt=False, intra_option=False).save(tmp_path / "explicit")
    kept = SMDPDQN.load(tmp_path / "explicit", env=DummyVecEnv([chain]), device="cpu")
    assert (kept.interrupt, kept.intra_option) == (False, False)
    kept.set_env(DummyVecEnv([chain]))
    assert kept.interrupt is False
    kept.learn(20)


def _drop_data_key(path: Path, key: str) -> None:
    """Rewrite an SB3 zip without ``key`` in its ``data`` (a file from before that key)."""
    with zipfile.ZipFile(path) as archive:
        entries = {name: archive.read(name) for name in archive.namelist()}
    data = json.loads(entries["data"])
    assert key in data
    del data[key]
    entries["data"] = json.dumps(data).encode()
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        for name, blob in entries.items():
            archive.writestr(name, blob)
    path.write_bytes(buffer.getvalue())


@pytest.mark.parametrize("flags", [(False, False), (True, False), (True, True)])
def test_old_style_file_with_bools_loads_unchanged(
    tmp_path: Path, flags: tuple[bool, bool]
) -> None:
    interrupt, intra_option = flags
    model(chain(), interrupt=interrupt, intra_option=intra_option).save(tmp_path / "old")
    _drop_data_key(tmp_path / "old.zip", "_auto_option_flags")
    old = SMDPDQN.load(tmp_path / "old", env=DummyVecEnv([chain]), device="cpu")
    assert (old.interrupt, old.intra_option) == flags
    assert old.replay_buffer.n_envs == 1  # type: ignore[union-attr]
    old.set_env(DummyVecEnv([ThreeActions]))
    assert old.interrupt is interrupt  # explicit: not re-resolved
