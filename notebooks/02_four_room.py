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
# # Four-Room: SMILe's Table 1 and Fig. 3 at a small budget
#
# The paper's first experiment (§4.1) uses the four-room grid of Sutton, Precup & Singh
# (1999): 104 cells, actions down/right/up/left that fail with probability 0.3 (then a
# random neighbour). SMILe develops **four skills** with no task. Then, for many random
# goal cells, Q-learning learns to reach the goal from the top-left corner for 100 episodes,
#
# - with primitives only (*Q-Learning*),
# - with primitives + four options to *random* goal cells (*Random*), learned with the same
#   acquisition procedure and budget,
# - with primitives + the four SMILe options (*SMILe*),
#
# and the sum of primitive steps over the 100 episodes is recorded (Table 1: mean and max
# over goals). Fig. 3 shows where SMILe put its subgoals over many development runs.
#
# Part 1 watches one development run; part 2 runs the protocol,
# `smile_sb3.experiments.four_room.run(FourRoomConfig(...))` (also
# `smile-sb3 reproduce four-room`). At `BUDGET = "small"` it uses a handful of goals and
# seeds, so its numbers are noisy; `"paper"` is the paper's 1000 goals (minutes, with all
# CPUs).

# %% tags=["parameters"]
BUDGET = "small"  # "small" (the tests, under a minute), "medium", "paper"
SEED = 0

# %%
BUDGETS = {
    "small": dict(goals=10, seeds=2, density_runs=4, jobs=1),
    "medium": dict(goals=200, seeds=3, density_runs=20, jobs=0),
    "paper": dict(goals=1000, seeds=5, density_runs=100, jobs=0),
}
B = BUDGETS[BUDGET]

# %matplotlib inline
import json
from pathlib import Path

import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

import smile_sb3
from smile_sb3 import SMILe
from smile_sb3.envs import FourRoomEnv
from smile_sb3.experiments.four_room import METHODS, FourRoomConfig, format_table, run


def show(fig):
    # display a figure and close it, whatever the matplotlib backend (smile_sb3's
    # plotting helpers select the non-interactive Agg one, where plt.show() shows nothing)
    display(fig)
    plt.close(fig)

room = FourRoomEnv(render_mode="ansi")
room.reset(seed=SEED)
print(room.render())  # A: the agent at the start state; hallways: states 25, 51, 62, 88

# %% [markdown]
# ## 1. One development run, iteration by iteration
#
# `SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=...)` with its defaults (the protocol's
# development too): 50 babbling episodes of up to 1000 decisions, 200 acquisition episodes.
# In each iteration SMILe babbles with the options it has, builds the empirical model `P`
# over the visited states, computes the local interest `rho` (Eq. 1) and the global
# interest `I = rho + 0.9 P I` (Eq. 2), and learns an option to `argmax I` (known subgoals
# excluded). Because the next babbling phase uses the new option, the visit statistics,
# and so the interest, change from one iteration to the next.

# %%
agent = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=SEED)
options = agent.develop(n_skills=4)
print(options, "cells", [room.cell(s) for s in options.subgoals])

def draw(ax, values, title, marks=()):
    img = room.grid_values(np.array([np.nan if v is None else v for v in values], float))
    lo = np.nanpercentile(img, 5)  # a robust colour scale: a few outliers stay dark
    im = ax.imshow(np.ma.masked_invalid(img), cmap="viridis", vmin=lo)
    for s in marks:
        r, c = room.cell(s)
        ax.plot(c, r, "r*", markersize=14, markeredgecolor="white")
    ax.set_title(title, fontsize=8)
    ax.set_xticks([]), ax.set_yticks([])
    return im

fig, axes = plt.subplots(2, 4, figsize=(13, 6.5))
for k, rec in enumerate(agent.records):
    draw(axes[0, k], rec.local_interest, f"rho (Eq. 1), iteration {k}")
    draw(axes[1, k], rec.interest, f"I (Eq. 2), iteration {k}: subgoal {rec.subgoal}",
         [rec.subgoal] if rec.subgoal is not None else [])
fig.tight_layout()
show(fig)

for rec in agent.records:
    print(f"iteration {rec.iteration}: subgoal {rec.subgoal} at {room.cell(rec.subgoal)}, "
          f"prominence {rec.prominence:.3f}, babbling {rec.steps['babbling_primitive']:,} "
          f"+ acquisition {rec.steps['acquisition_primitive']:,} primitive steps, "
          f"initiation set {rec.initiation_size} states")

# %% [markdown]
# What an option does where it may start: its greedy choice in each state of its
# initiation set (arrows: primitives; `o1`, `o2`, ...: a call to an earlier option).

# %%
arrows = {0: (0, 0.35), 1: (0.35, 0), 2: (0, -0.35), 3: (-0.35, 0)}  # down right up left
fig, axes = plt.subplots(1, len(options), figsize=(3.3 * len(options), 3.4))
for ax, o in zip(np.atleast_1d(axes), options):
    ax.imshow(room.walls, cmap="Greys")
    for s in np.flatnonzero(o.initiation):
        r, c = room.cell(s)
        a = int(o.policy[s])
        if a < 4:
            ax.arrow(c - arrows[a][0] / 2, r - arrows[a][1] / 2, *arrows[a],
                     head_width=0.25, color="tab:blue", length_includes_head=True)
        else:
            ax.text(c, r, f"o{a - 3}", ha="center", va="center", fontsize=6,
                    color="tab:green")
    r, c = room.cell(o.subgoal)
    ax.plot(c, r, "r*", markersize=14)
    ax.set_title(o.name, fontsize=8)
    ax.set_xticks([]), ax.set_yticks([])
show(fig)

# %% [markdown]
# ## 2. The protocol: Table 1, Fig. 3 and learning curves
#
# `FourRoomConfig` is a dataclass with one documented field per choice (its defaults are
# the paper's protocol, except the task learner, which follows `OptionQLearning`'s
# defaults, and the options' termination, `option_termination="auto"`: SMILe's default,
# `"learned"`; `paper_literal=True` gives the paper's learner and termination); `run(cfg)`
# develops the SMILe and
# Random option sets, draws the
# goals, runs every (seed, goal, method) task with a seed derived from
# `(seed, dev seed, goal, method)` (results do not depend on `jobs`), and writes
# `results.json` (the same bytes for every run and `jobs`), `timing.json` (wall times),
# `table.md` and option files to `cfg.out`. Here the figures are drawn
# inline from the returned results instead of PNG files.

# %%
cfg = FourRoomConfig(**B, seed=SEED, out="runs/four_room", figures=False, progress=False)
results = run(cfg)
display(Markdown(format_table(results)))
t = json.loads((Path(cfg.out) / "timing.json").read_text())  # wall times
print(f"{t['wall_s']:.1f} s: development {t['development_s']:.1f} s, "
      f"{t['task_primitive_steps']:,} task primitive steps in {t['tasks_s']:.1f} s")

# %% [markdown]
# **Fig. 3**: how often each cell was chosen as a subgoal over `density_runs` development
# runs (left: all skills; right: per skill). The paper reports subgoals in the middle of
# the rooms.

# %%
density = np.asarray(results["subgoal_density"])  # (skills, n_states)
n_runs = max(cfg.seeds, cfg.density_runs)
fig = plt.figure(figsize=(12, 4.5))
grid = fig.add_gridspec(2, 2 + (cfg.skills + 1) // 2)
ax = fig.add_subplot(grid[:, :2])
im = draw(ax, density.sum(axis=0) / n_runs,
          f"Fig. 3: subgoals per development run ({n_runs} runs x {cfg.skills} skills)")
fig.colorbar(im, ax=ax, fraction=0.046)
for k in range(cfg.skills):
    draw(fig.add_subplot(grid[k % 2, 2 + k // 2]), density[k], f"skill {k + 1}")
show(fig)

# %% [markdown]
# **Learning curves**: primitive steps per episode over the 100 episodes of a task, mean
# over goals and development seeds (band: 25-75% of the goals). Table 1's means are the
# areas under the mean curves.

# %%
fig, ax = plt.subplots(figsize=(8, 3.8))
x = np.arange(1, cfg.episodes + 1)
for m in METHODS:
    c = results["curves"][m]
    ax.plot(x, c["mean"], label=m)
    ax.fill_between(x, c["q25"], c["q75"], alpha=0.2)
ax.set_yscale("log")
ax.set_xlabel("episode")
ax.set_ylabel("primitive steps per episode")
ax.legend()
show(fig)

ratio = results["summary"]["ratios"]["smile"]
print(f"SMILe / Q-learning, mean steps: {ratio['mean']:.2f} "
      f"(95% CI {ratio['mean_ci'][0]:.2f}-{ratio['mean_ci'][1]:.2f}; paper "
      f"{ratio['paper_mean']:.2f}); SMILe better on "
      f"{100 * ratio['per_goal_win_rate']:.0f}% of the goals")

# %% [markdown]
# ## Reading the result
#
# - Table 1 sets the three methods side by side with the paper's numbers; with
#   `BUDGET = "small"` the confidence intervals are wide (two development seeds, ten
#   goals): run `"medium"` or `"paper"` before concluding anything.
# - Options help a task when they take the agent, in one decision, to places it must pass
#   through anyway (hallways, room centres); options that lead away from the goal, or that
#   are offered in states where they are useless, cost primitive steps while the learner
#   explores them. The *Random* baseline isolates that effect: same number of options,
#   same acquisition budget, subgoals chosen without interest.
# - Knobs worth varying (all `FourRoomConfig` fields, also CLI flags): `initiation`
#   (`"learned"` or `"all"`), `local_interest` (`smile`, `entropy`, `controllability`),
#   `acquisition_episodes`, `step_cap`, `goal_set`, `map` (`"10x10"` or your own ASCII
#   map).
# - At the paper's budget (1000 goals x 5 seeds, `benchmarks/four_room_table1.md`), with these
#   defaults SMILe / Q-learning is 0.72 on the mean and 0.61 on the max on 13x13 (paper: 0.74 /
#   0.57), Random / Q-learning 0.84 / 0.92 (paper: 1.36 / 1.90); with `paper_literal=True` 3.20 /
#   3.84 and 5.88 / 4.11. On 10x10 the defaults give 0.78 / 0.82; `smile-sb3 reproduce sweep`
#   (`benchmarks/sweep.md`) says which factors matter and what limits the 10x10 figures.
