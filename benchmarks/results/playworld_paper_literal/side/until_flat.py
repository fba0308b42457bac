"""Side experiment E: develop on the Playworld until the interest flattens (capped), per seed.

Usage: ``python until_flat.py [option_rule] [seeds] [cap]`` (default ``learned 3 30``); prints
one JSON line per seed (skills, whether the interest flattened, steps, episodes, prominence of
each iteration, subgoals). Same stage-one settings and seeds as ``smile-sb3 reproduce
playworld``.
"""

from __future__ import annotations

import json
import sys
import time

from smile_sb3.experiments.playworld import PlayworldConfig, _develop
from smile_sb3.experiments.runner import task_seed


def main(rule: str = "learned", seeds: int = 3, cap: int = 30) -> None:
    """Print one JSON line per seed."""
    for i in range(seeds):
        cfg = PlayworldConfig(max_skills=cap, option_rule=rule)
        t = time.perf_counter()
        agent, phases, env = _develop(cfg, task_seed(cfg.base_seed, i, 0))
        row = {
            "run": i,
            "rule": rule,
            "cap": cap,
            "skills": len(agent.options),
            "flattened": agent.flattened,
            "steps": sum(p["primitive_steps"] for p in phases),
            "episodes": sum(len(p["episode_lengths"]) for p in phases),
            "prominence": [round(r.prominence, 3) for r in agent.records],
            "subgoals": [
                env.describe_state(agent.indexer.observation(o.subgoal)) for o in agent.options
            ],
            "seconds": round(time.perf_counter() - t, 1),
        }
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    args = sys.argv[1:]
    main(args[0] if args else "learned", *(int(a) for a in args[1:3]))
