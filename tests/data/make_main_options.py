"""Write the options files in this folder with the code of the commit they are named after.

Run once, with that commit's package on ``sys.path`` (not the current one)::

    PYTHONPATH=<that commit's package> python tests/data/make_main_options.py OUT_DIR COMMIT

It writes ``fourroom_tabular.zip`` (two tabular skills on Four-Room) and ``frozenlake_network.zip``
(one network skill on FrozenLake) and ``expected.json`` (what the test checks after loading).
``tests/test_options_io.py`` checks that the current code still loads them.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

import smile_sb3
from smile_sb3 import SMILe

try:  # where it lives now (the files were written before it moved)
    from smile_sb3.skills import DQNSkillLearner
except ImportError:
    from smile_sb3.smdp_dqn import DQNSkillLearner


def main(out: Path, commit: str) -> None:
    out.mkdir(parents=True, exist_ok=True)
    env = gym.make("smile_sb3/FourRoom-v0")
    tab = SMILe(env, seed=0, babbling_episodes=10, acquisition_episodes=60).develop(n_skills=2)
    tab.save(out / "fourroom_tabular.zip")
    lake = gym.make("FrozenLake-v1", is_slippery=False)
    learner = DQNSkillLearner(
        total_timesteps=200, learning_starts=50, policy_kwargs={"net_arch": [8]}
    )
    net = SMILe(
        lake,
        seed=0,
        babbling_episodes=5,
        babbling_episode_steps=50,
        acquisition_episode_steps=50,
        skill_learner=learner,
    ).develop(n_skills=1)
    net.save(out / "frozenlake_network.zip")
    expected = {
        "written_by": f"smile_sb3 at {commit} ({Path(smile_sb3.__file__).parent})",
        "fourroom_tabular": {
            "subgoals": tab.subgoals,
            "policies": [o.policy.tolist() for o in tab],
            "initiation_sizes": [int(o.initiation.sum()) for o in tab],
        },
        "frozenlake_network": {
            "subgoals": net.subgoals,
            "policies": [o.policy.tolist() for o in net],
            "q_values_state_0": [
                np.round(o.q_values(np.int64(0)), 6).tolist()
                for o in net  # type: ignore[attr-defined]
            ],
        },
    }
    (out / "expected.json").write_text(json.dumps(expected) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main(Path(sys.argv[1]), sys.argv[2])
