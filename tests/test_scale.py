"""Cost in visited states: a 1e7-state Discrete space develops a skill without per-state
Python objects (numpy arrays of n_states are fine; lists, dicts or rows per state are not)."""

from __future__ import annotations

import json
import subprocess
import sys

_BIG = """
import json, sys, tracemalloc
import gymnasium as gym
import numpy as np
from smile_sb3 import SMILe

SIDE = 3163  # 10,004,569 states
PROBES = (100, 300)  # primitive steps: mid-babbling (2 x 100 steps), then mid-acquisition
python_mib = []

class OpenGrid(gym.Env):
    def __init__(self):
        self.observation_space = gym.spaces.Discrete(SIDE * SIDE)
        self.action_space = gym.spaces.Discrete(4)
        self.pos = 0
        self.t = 0
    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.pos = (SIDE // 2) * SIDE + SIDE // 2
        return np.int64(self.pos), {}
    def step(self, action):
        self.t += 1
        if self.t in PROBES:  # Python-object memory (tracemalloc domain 0, not numpy's)
            snap = tracemalloc.take_snapshot().filter_traces([tracemalloc.DomainFilter(True, 0)])
            python_mib.append(sum(t.size for t in snap.traces) / 2**20)
        r, c = divmod(self.pos, SIDE)
        a = int(action)
        r = max(r - 1, 0) if a == 0 else min(r + 1, SIDE - 1) if a == 1 else r
        c = max(c - 1, 0) if a == 2 else min(c + 1, SIDE - 1) if a == 3 else c
        self.pos = r * SIDE + c
        return np.int64(self.pos), 0.0, False, False, {}

env = gym.wrappers.TimeLimit(OpenGrid(), max_episode_steps=100)
tracemalloc.start()
agent = SMILe(env, seed=0, babbling_episodes=2, babbling_episode_steps=100,
              acquisition_episodes=5, acquisition_episode_steps=100, min_prominence=0.0)
options = agent.develop(n_skills=1)
rec = agent.records[0]
json.dump({"skills": len(options), "n_states": rec.n_states,
           "visited": len(rec.visited_states), "record_keys": sorted(rec.to_dict()),
           "python_mib": python_mib, "subgoal": rec.subgoal,
           "policy_size": int(options[0].policy.size)}, sys.stdout)
"""


def test_ten_million_states_without_per_state_python_objects() -> None:
    res = subprocess.run([sys.executable, "-c", _BIG], capture_output=True, text=True,
                         check=False, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    out = json.loads(res.stdout)
    assert out["skills"] == 1 and out["subgoal"] is not None
    assert out["n_states"] == out["policy_size"] == 3163 * 3163
    assert 0 < out["visited"] < 1000  # the record holds the visited states only
    # a list of 1e7 Python objects would be >= 76 MiB of domain-0 memory mid-phase
    assert len(out["python_mib"]) == 2
    assert max(out["python_mib"]) < 40, out["python_mib"]
