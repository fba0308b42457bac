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
# # Playworld: salient events, skills and five tasks (SMILe Fig. 5-7, small)
#
# The paper's second experiment (§4.2) is a robot playroom after Stout, Konidaris & Barto
# (2005): two rooms and a door; in the left room a light panel and a door panel, in the
# right room a charger. In the dark every action fails with probability 0.2, the door is
# not perceived and the door panel does nothing. Salient events: light on/off, door
# open/close, charge.
#
# SMILe develops skills with no reward (stage one); then two Q-learners face five tasks in
# turn, 1,000 episodes each, without restarting (stage two): one with the three primitives,
# one with primitives + SMILe's options. The paper's story: the events babbling produces
# change as skills accumulate (Fig. 5); with options each new task is learned faster
# (Fig. 6), so that SMILe's total, development included, soon falls below Q-learning's
# (Fig. 7).
#
# This notebook shows the env and its events, one babbling / motivating phase by hand,
# then the protocol of `smile_sb3.experiments.playworld` at a small budget. Which facts
# are the paper's and which are ours is documented on `PlayworldEnv` and in the module.

# %% tags=["parameters"]
BUDGET = "small"  # "small" (the tests, under a minute), "paper" (the paper's budget)
SEED = 0

# %%
BUDGETS = {
    "small": dict(seeds=2, max_skills=5, babbling_episodes=20, acquisition_episodes=100,
                  task_episodes=60, episode_step_cap=2000),
    "paper": dict(seeds=5),  # PlayworldConfig's defaults: 6 skills, 1,000 episodes per task
}
B = BUDGETS[BUDGET]

# %matplotlib inline
import matplotlib.pyplot as plt
import numpy as np
from IPython.display import display
from gymnasium.wrappers import TimeLimit

import smile_sb3
from smile_sb3 import OptionQLearning, OptionSet, OptionsWrapper, SMILe, StateIndexer
from smile_sb3.envs import PlayworldEnv
from smile_sb3.envs.playworld import ACTION_NAMES, EVENT_NAMES
from smile_sb3.experiments.playworld import PlayworldConfig, run_seed
from smile_sb3.smile import IterationRecord


def show(fig):
    # display a figure and close it, whatever the matplotlib backend (smile_sb3's
    # plotting helpers select the non-interactive Agg one, where plt.show() shows nothing)
    display(fig)
    plt.close(fig)


# %% [markdown]
# ## 1. The env, its observations and its events
#
# The observation is `[x, y, orientation, light, door, charge]` (`MultiDiscrete`);
# `StateIndexer` numbers it mixed-radix, so SMILe and tabular learners see one state id.
# `info["events"]` lists the salient events of each step; `describe_state(obs)` reads an
# observation aloud. `set_task(k)` (tasks 1-5) switches the reward between episodes.

# %%
env = PlayworldEnv(render_mode="ansi")
obs, info = env.reset(seed=SEED)
print(env.render())
print(env.observation_space, "->", StateIndexer(env.observation_space).n_states,
      "state ids; actions:", ACTION_NAMES)
print("events:", EVENT_NAMES)

rng = np.random.default_rng(SEED)
counts = dict.fromkeys(EVENT_NAMES, 0)
for t in range(5000):  # a random walk: which events happen, and when?
    obs, r, terminated, truncated, info = env.step(int(rng.integers(3)))
    for ev in info["events"]:
        if counts[ev] == 0:  # print the first occurrence of each event
            print(f"step {t:4d}: {ev:10s} -> {env.describe_state(obs)}")
        counts[ev] += 1
print("events in 5000 random steps:", counts)

# %% [markdown]
# ## 2. One babbling and motivating phase, by hand
#
# `develop()` repeats three public steps, which you can also call yourself:
# `agent.babble(seed, record)` returns the decision-level `TransitionModel` (and fills the
# record, including `record.events`, the counts of `info["events"]`);
# `agent.motivate(model, record)` returns the subgoal (or `None` when the interest is
# flat); `agent.acquire(subgoal, seed, record)` learns the option.

# %%
agent = SMILe(TimeLimit(PlayworldEnv(), 500), seed=SEED,
              babbling_episodes=B.get("babbling_episodes", 50))
rec = IterationRecord(iteration=0)
model = agent.babble(seed=SEED, record=rec)
subgoal = agent.motivate(model, rec)
print(f"babbling: {rec.steps['babbling_primitive']:,} primitive steps, "
      f"{np.count_nonzero(rec.babbling_counts)} states left at least once, "
      f"events {rec.events}")
print(f"most interesting state: {subgoal} = "
      f"{env.describe_state(agent.indexer.observation(subgoal))} "
      f"(prominence {rec.prominence:.3f})")

# %% [markdown]
# ## 3. The protocol: stage one and stage two, a few seeds
#
# `PlayworldConfig` holds every choice (defaults: the paper's, plus documented choices of
# ours, e.g. `option_rule="learned"`: an option starts and runs only where its acquisition
# learned a value, and stage two's learners with `OptionQLearning`'s defaults;
# `paper_literal=True` gives the paper's). At the paper's budget (5 seeds,
# `benchmarks/results/playworld/NOTES.md`) the defaults give Q-learning / SMILe 0.94 at the end
# of task 5 (paper: almost 2; the paper's learner 0.11, trapped in task 2), and 1.43 over stage
# two alone. `run_seed((cfg, i))` does one full run and returns a
# JSON-able dict;
# `run(cfg)` runs `cfg.seeds` of them (in parallel with `jobs`), writes `results.json`,
# `summary.md` and the figures (also `smile-sb3 reproduce playworld`). Here we call
# `run_seed` and draw the figures inline.

# %%
cfg = PlayworldConfig(**B, base_seed=SEED, progress=False)
cfg.validate()
runs = [run_seed((cfg, i)) for i in range(cfg.seeds)]
for r in runs:
    d = r["development"]
    print(f"run {r['run']}: {d['n_skills']} skills in {d['episodes']} episodes, "
          f"{d['primitive_steps']:,} primitive steps "
          f"(paper: 6 skills, about 2,100 episodes, 250,000 steps)")
    for sk in d["skills"]:
        print(f"   {sk['skill']}. {sk['description']}")

# %% [markdown]
# **Events per babbling phase** (run 0): what random play with the skills of the moment
# produces. The paper's Fig. 5 shows the shift: at first mostly light switching, which
# random actions find; door and charge events need a sequence of them (light on, door
# panel, through the door, to the charger) and become frequent only once skills make the
# steps cheap. **Fig. 5**: the events of two babbling phases on a time axis of primitive
# steps.

# %%
d0 = runs[0]["development"]
print("phase skills " + " ".join(f"{ev:>10s}" for ev in EVENT_NAMES))
for ph in d0["babbling_events"]:
    print(f"{ph['phase']:5d} {ph['skills']:6d} "
          + " ".join(f"{ph['counts'][ev]:10d}" for ev in EVENT_NAMES))

timelines = d0["fig5_timelines"]
fig, axes = plt.subplots(len(timelines), 1, figsize=(10, 1.6 * len(timelines) + 0.5),
                         squeeze=False)
for ax, (phase, events) in zip(axes[:, 0], timelines.items()):
    for k, name in enumerate(EVENT_NAMES):
        t = [step for step, ev in events if ev == name]
        ax.scatter(t, [k] * len(t), marker="|", s=150, color=f"C{k}")
    ax.set_yticks(range(len(EVENT_NAMES)), EVENT_NAMES, fontsize=7)
    ax.set_ylim(-0.5, len(EVENT_NAMES) - 0.5)
    ax.set_title(f"Fig. 5: babbling phase {phase}", fontsize=9)
axes[-1, 0].set_xlabel("primitive step within the phase")
fig.tight_layout()
show(fig)

# %% [markdown]
# **Fig. 6**: primitive steps per stage-two episode (moving average within each task),
# mean over seeds. **Fig. 7**: total primitive steps; SMILe's starts at its stage-one
# (development) steps.

# %%
n_tasks = len(cfg.tasks)
steps = {l: np.array([r["stage_two"][l]["steps"] for r in runs], float)
         for l in ("q_learning", "smile")}
w = max(1, cfg.task_episodes // 10)

def smooth(x):  # moving average within each task block
    blocks = x.reshape(n_tasks, cfg.task_episodes)
    return np.concatenate([np.convolve(b, np.ones(w) / w, mode="same") for b in blocks])

fig, (ax6, ax7) = plt.subplots(1, 2, figsize=(13, 4))
dev = np.array([r["development"]["primitive_steps"] for r in runs], float)
for l, label in (("q_learning", "Q-learning (primitives)"), ("smile", "SMILe options")):
    ax6.plot(smooth(steps[l].mean(axis=0)), label=label)
    total = np.cumsum(steps[l], axis=1) + (dev[:, None] if l == "smile" else 0)
    ax7.plot(total.mean(axis=0), label=label)
for ax in (ax6, ax7):
    for k in range(1, n_tasks):
        ax.axvline(k * cfg.task_episodes, color="0.6", lw=0.8)
    ax.set_xlabel(f"stage-two episode (tasks {list(cfg.tasks)}, "
                  f"{cfg.task_episodes} episodes each)")
    ax.legend(fontsize=8)
ax6.set_yscale("log")
ax6.set_ylabel("primitive steps per episode")
ax6.set_title("Fig. 6", fontsize=9)
ax7.set_ylabel("total primitive steps")
ax7.set_title("Fig. 7 (SMILe includes its development)", fontsize=9)
show(fig)

for k, task in enumerate(cfg.tasks):
    sl = slice(k * cfg.task_episodes, (k + 1) * cfg.task_episodes)
    print(f"task {task}: Q-learning {steps['q_learning'][:, sl].sum(1).mean():>10,.0f}"
          f"  SMILe {steps['smile'][:, sl].sum(1).mean():>10,.0f} primitive steps")
q_tot = steps["q_learning"].sum(1)
s_tot = steps["smile"].sum(1) + dev
print(f"Q-learning total / SMILe total (development included): "
      f"{np.mean(q_tot / s_tot):.2f} (paper: almost 2)")

# %% [markdown]
# ## 4. Stage two yourself: the skills on a new task
#
# `run_seed` returns the options as bytes (`"_options"`; `run` writes them to
# `seed_<i>/options.zip`). With `option_rule="learned"` each option also stores the states
# where it stops because it learned nothing there (`option.termination`), and loading
# restores them. Then it is the quickstart's
# recipe: `OptionsWrapper(TimeLimit(PlayworldEnv(task=k), cap), options, gamma)` and any
# learner; `env.get_wrapper_attr("set_task")(k2)` switches to the next task and keeps the
# learner's `Q`.

# %%
options = OptionSet.from_bytes(runs[0]["_options"])
task_env = OptionsWrapper(TimeLimit(PlayworldEnv(task=1), 2000), options, gamma=0.95,
                          max_option_steps=cfg.max_option_steps)
learner = OptionQLearning(task_env, learning_rate=0.6, exploration_rate=0.2, gamma=0.95,
                          seed=SEED)
for task in (1, 2):
    task_env.get_wrapper_attr("set_task")(task)
    before = learner.num_episodes
    learner.learn(total_timesteps=10**9, max_episodes=20, reset_num_timesteps=False,
                  log_interval=0)
    lengths = learner.episode_lengths[before:]
    print(f"task {task}: 20 episodes, primitive steps per episode: first {lengths[0]}, "
          f"last {lengths[-1]}")
