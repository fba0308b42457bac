# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     notebook_metadata_filter: -jupytext.text_representation.jupytext_version
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # SMILe on MiniGrid: skills in a world no one here built
#
# [MiniGrid](https://minigrid.farama.org) (Farama) is where Gymnasium's users keep their
# discrete grid worlds. Its observation is a `Dict` holding the agent's 7x7 egocentric
# image, which SMILe cannot number as states; the world's symbolic state (the agent's cell
# and direction, what it carries, the doors) lives on `env.unwrapped`.
# `smile_sb3.wrappers.MiniGridState` makes that state the observation (a `MultiDiscrete`),
# fixes the layout (`fixed_layout=seed`, default 0), removes the goal for task-free
# development (`goal=False`) or moves it (`goal=(x, y)`), and reports events (`"pickup
# yellow key"`, `"open yellow door"`) in `info["events"]`.
#
# This notebook develops SMILe skills on MiniGrid-FourRooms-v0, draws their subgoals on
# MiniGrid's own rendering, trains a task with and without them, and looks at what the
# skills reach on DoorKey. It needs `pip install "smile-sb3[minigrid]"`. The command line
# does the same: `smile-sb3 develop --env MiniGrid-FourRooms-v0` (the adapter is applied to
# MiniGrid ids, the goal removed) and `smile-sb3 train --algo q --env MiniGrid-FourRooms-v0
# --options runs/develop/options.zip --env-kwargs "goal=(15,3)" max_steps=1000`.

# %% tags=["parameters"]
BUDGET = "small"  # "small": under a minute (what the tests run); "full": SMILe's defaults
SEED = 0

# %%
BUDGETS = {
    "small": dict(skills=3, babbling_episodes=10, acquisition_episodes=60, goals=2,
                  episodes=40, door_key="MiniGrid-DoorKey-5x5-v0"),
    "full": dict(skills=4, babbling_episodes=50, acquisition_episodes=200, goals=6,
                 episodes=100, door_key="MiniGrid-DoorKey-8x8-v0"),
}
B = BUDGETS[BUDGET]

# %matplotlib inline
import gymnasium as gym
import matplotlib.pyplot as plt
import minigrid  # importing minigrid registers its env ids
import numpy as np
from IPython.display import display

from smile_sb3 import OptionQLearning, OptionsWrapper, SMILe, StateIndexer
from smile_sb3.plotting import plot_interest_maps
from smile_sb3.wrappers import MiniGridState
from smile_sb3.wrappers.minigrid import plot_minigrid_states

ENV_ID = "MiniGrid-FourRooms-v0"
STEP_CAP = 1000  # MiniGrid's max_steps (FourRooms' own is 100): the Four-Room protocol's cap


def show(fig):
    # display a figure and close it, whatever the matplotlib backend
    display(fig)
    plt.close(fig)


# %% [markdown]
# ## 1. The adapter: MiniGrid's symbolic state as the observation
#
# `MiniGridState(gym.make("MiniGrid-FourRooms-v0"))`: FourRooms has no object to carry and no
# door, so the default `actions="auto"` keeps left / right / forward, and the observation is
# `(x, y, direction)` with `x` and `y` counted inside the outer wall (`offset = 1`).
# `describe` reads an observation in MiniGrid's coordinates. Every reset regenerates the
# layout of seed 0: the door positions, the agent's start and (here removed) the goal.

# %%
env = MiniGridState(gym.make(ENV_ID), goal=False, max_steps=STEP_CAP)
obs, info = env.reset(seed=SEED)
print(env.observation_space, env.action_names, env.component_names)
print("obs", obs, "=", env.describe(obs), "; state id", StateIndexer(env.observation_space).index(obs))
fig, ax = plt.subplots(figsize=(4, 4))
ax.imshow(env.unwrapped.get_frame(highlight=False))
ax.set_axis_off()
ax.set_title("MiniGrid-FourRooms-v0, layout of seed 0 (goal removed)", fontsize=9)
show(fig)

# %% [markdown]
# ## 2. Development: `SMILe(MiniGridState(...)).develop(n)`
#
# SMILe babbles (uniformly random admissible actions), finds the most interesting state by
# Eq. 1-2 and learns an option to it, then again with the new option among its actions.
# MiniGrid's step builds its egocentric image; the adapter discards it, so it skips building
# it (`skip_obs`, on by default where safe): about an order of magnitude faster (see
# `benchmarks/results/minigrid/table.md`).

# %%
agent = SMILe(env, seed=SEED, babbling_episodes=B["babbling_episodes"],
              acquisition_episodes=B["acquisition_episodes"])
options = agent.develop(B["skills"])
indexer = StateIndexer(env.observation_space)
for rec, subgoal in zip(agent.records, options.subgoals):
    print(f"skill {rec.iteration}: subgoal {subgoal} = {env.describe(indexer.observation(subgoal))},",
          f"reached in {rec.steps['acquisition_reached']}/{rec.steps['acquisition_episodes']}",
          "acquisition episodes")

# %% [markdown]
# ## 3. The subgoals on MiniGrid's rendering, and the interest maps
#
# `plot_minigrid_states(env, states)` marks states (ids or observations) on MiniGrid's own
# frame: a star at the agent's cell, an arrow for its direction. `plot_interest_maps` draws
# the interest `I` of each iteration on the grid (the maximum over the four directions of a
# cell); `MiniGridState` tells it where each state lies (`grid_shape`, `state_cell`).

# %%
show(plot_minigrid_states(env, options.subgoals, title="SMILe subgoals (skill number)"))
show(plot_interest_maps(env, agent.records, title="interest I per iteration"))

# %% [markdown]
# ## 4. A task with and without the skills
#
# A task is a goal cell: `MiniGridState(..., goal=(x, y))` moves MiniGrid's Goal tile there
# (reward `1 - 0.9 * steps / max_steps` on arrival, which ends the episode). The observation
# does not change with the goal, so the options developed without one carry over.
# `free_cells()` lists the cells a goal may take: a Table-1-style protocol draws goals from
# it. Below, `OptionQLearning` learns each task from scratch, with primitives only and with
# primitives plus the skills (`OptionsWrapper`); we count primitive steps per episode.

# %%
cells = env.free_cells()
goals = [cells[i] for i in np.random.default_rng(SEED).choice(len(cells), B["goals"], replace=False)]


def learn(goal, opts, seed):
    task = MiniGridState(gym.make(ENV_ID), goal=goal, max_steps=STEP_CAP)
    model = OptionQLearning(OptionsWrapper(task, opts, gamma=0.95, max_option_steps=STEP_CAP),
                            learning_rate=0.6, exploration_rate=0.2, gamma=0.95, seed=seed)
    model.learn(2**62, max_episodes=B["episodes"], log_interval=0)
    return np.asarray(model.episode_lengths)


curves = {name: [learn(g, opts, SEED + i) for i, g in enumerate(goals)]
          for name, opts in (("Q-learning (primitives)", None), ("with SMILe skills", options))}
fig, ax = plt.subplots(figsize=(6, 3.5))
for name, runs in curves.items():
    total = np.mean([r.sum() for r in runs])
    ax.plot(np.mean(runs, axis=0), label=f"{name}: {total:,.0f} steps in all")
ax.set_xlabel("episode")
ax.set_ylabel("primitive steps (mean over goals)")
ax.set_title(f"{len(goals)} goals {goals}, {B['episodes']} episodes each", fontsize=9)
ax.legend(fontsize=8)
show(fig)

# %% [markdown]
# At this budget (a few goals, one development seed) the numbers are noise.
# `benchmarks/bench_minigrid.py` runs more goals and development seeds (its results:
# `benchmarks/results/minigrid/table.md`).
#
# ## 5. DoorKey: skills that pick up the key and open the door
#
# With a key and a locked door in the layout, `actions="auto"` adds pickup and toggle, and the
# observation adds what the agent carries and the door's state (open / closed / locked). The
# events of each step are in `info["events"]`; SMILe counts those of its babbling phases
# (`IterationRecord.events`).

# %%
door_key = MiniGridState(gym.make(B["door_key"]), goal=False, max_steps=STEP_CAP)
print(door_key.observation_space, door_key.action_names, door_key.component_names)
dk_agent = SMILe(door_key, seed=SEED, babbling_episodes=B["babbling_episodes"],
                 acquisition_episodes=B["acquisition_episodes"])
dk_options = dk_agent.develop(2)
dk_indexer = StateIndexer(door_key.observation_space)
for rec, subgoal in zip(dk_agent.records, dk_options.subgoals):
    print(f"skill {rec.iteration}: {door_key.describe(dk_indexer.observation(subgoal))}")
    print("   events while babbling before it:", rec.events)
door_key.reset(seed=SEED)
show(plot_minigrid_states(door_key, dk_options.subgoals, title=f"{B['door_key']}: SMILe subgoals"))
