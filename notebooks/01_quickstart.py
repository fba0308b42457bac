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
# # SMILe quickstart: skills for your own discrete env
#
# **SMILe** (Self-Motivated Incremental Learning; Bonarini, Lazaric & Restelli, SAB 2006)
# runs *before* there is a task. An agent with no reward
#
# 1. **babbles**: acts at random with the actions it has, and counts the transitions it
#    sees (an empirical model `P` of the env, over state ids);
# 2. **is motivated**: computes how *interesting* each state is, a local measure `rho`
#    (Eq. 1) propagated through the model by a Bellman-like equation,
#    `I = rho + gamma P I` (Eq. 2), and picks the most interesting state as a *subgoal*;
# 3. **acquires a skill**: learns, by SMDP Q-learning (Eq. 3), an *option* that reaches the
#    subgoal, adds it to its repertoire, and starts again, now babbling with the new option
#    too (later options call earlier ones).
#
# For an SB3 user the result is simple: an `OptionSet` that
# `OptionsWrapper(env, options)` turns into extra actions, `Discrete(n_primitive +
# n_options)`. Any learner that takes a `Discrete` action space can then use the skills:
# the tabular `OptionQLearning` here, `SMDPDQN` in notebook 04.
#
# This notebook does the whole loop on Gymnasium's `FrozenLake-v1` in a few seconds.
# Change `BUDGET` below to `"full"` for SMILe's default budgets.

# %% tags=["parameters"]
BUDGET = "small"  # "small": seconds (what the tests run); "full": SMILe's defaults
SEED = 0

# %%
BUDGETS = {
    "small": dict(n_skills=3, babbling_episodes=20, acquisition_episodes=100,
                  train_decisions=10_000, eval_episodes=200),
    "full": dict(n_skills=4, babbling_episodes=50, acquisition_episodes=200,
                 train_decisions=50_000, eval_episodes=1000),
}
B = BUDGETS[BUDGET]

# %matplotlib inline
import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np
from IPython.display import display

import smile_sb3  # importing registers smile_sb3/FourRoom-v0 and smile_sb3/Playworld-v0
from smile_sb3 import OptionQLearning, OptionSet, OptionsWrapper, SMILe, StateIndexer
from smile_sb3.plotting import grid_layout, grid_values, plot_interest_map

ENV_ID, ENV_KWARGS = "FrozenLake-v1", dict(map_name="4x4", is_slippery=True)


def show(fig):
    # display a figure and close it, whatever the matplotlib backend (smile_sb3's
    # plotting helpers select the non-interactive Agg one, where plt.show() shows nothing)
    display(fig)
    plt.close(fig)


# %% [markdown]
# ## 1. The environment: discrete states, `Discrete` actions
#
# SMILe models the env as a Markov chain over *state ids*, so it needs a discrete
# observation space (`Discrete`, `MultiDiscrete`, `Tuple`/`Dict` of `Discrete`, or an
# integer `Box`) and a `Discrete` action space. `StateIndexer` is the bijection between
# observations and ids; for anything else (e.g. a float `Box`) you get a `TypeError`
# telling you to discretise first. Keep a `TimeLimit` inside: babbling episodes end on
# truncation too (`gym.make` adds one for registered envs).
#
# FrozenLake: reach the goal `G` from the start `S` on slippery ice (a move goes the
# intended way with probability 1/3 only, else sideways); a hole `H` ends the episode.

# %%
env = gym.make(ENV_ID, **ENV_KWARGS)
print("\n".join(row.tobytes().decode() for row in env.unwrapped.desc))
indexer = StateIndexer(env.observation_space)
obs, _ = env.reset(seed=SEED)
print(env.observation_space, env.action_space, "->", indexer.n_states, "state ids;",
      "obs", obs, "is state", indexer.index(obs))

# %% [markdown]
# ## 2. Development: `SMILe(env).develop(n_skills)`
#
# `SMILe` takes the env and a seed (every random number flows from it: same seed, same
# skills). Its keyword arguments are the knobs of the three phases; the main ones:
#
# - babbling: `babbling_episodes`, `babbling_episode_steps`;
# - motivating: `local_interest` (`"smile"`: Eq. 1), `interest_gamma` (Eq. 2),
#   `min_visits`, `min_prominence`;
# - acquisition: `acquisition_episodes`, `acquisition_episode_steps`, `learning_rate`,
#   `exploration_rate`, `gamma`, `skill_learner` (e.g. `DQNSkillLearner`);
# - the new option: `initiation_rule`, `initiation_coverage`, `max_option_steps`.
#
# Below `min_prominence` the interest is "flat" (nothing stands out): SMILe babbles again,
# and stops developing after `max_repeated_babbling` flat phases in a row.
#
# The env's own reward is ignored: the skill to a subgoal is learned with an intrinsic
# reward of 1 on arrival (`SubgoalRewardWrapper`). `agent.records` holds one record per
# iteration (interest vectors, subgoal, steps per phase, babbling counts).

# %%
agent = SMILe(
    gym.make(ENV_ID, **ENV_KWARGS),
    seed=SEED,
    babbling_episodes=B["babbling_episodes"],
    acquisition_episodes=B["acquisition_episodes"],
)
options = agent.develop(n_skills=B["n_skills"])
print(options)
for rec in agent.records:
    print(
        f"iteration {rec.iteration}: subgoal {rec.subgoal}"
        f" (prominence {rec.prominence:.2f}),"
        f" babbling {rec.steps['babbling_primitive']} steps,"
        f" acquisition {rec.steps['acquisition_primitive']} steps,"
        f" subgoal reached in {rec.steps['acquisition_reached']}"
        f"/{rec.steps['acquisition_episodes']} episodes,"
        f" initiation set of {rec.initiation_size} states"
    )

# %% [markdown]
# ## 3. Where is it interesting? The interest maps
#
# `plot_interest_map(env, interest, subgoals)` draws a per-state vector on a grid world
# (this package's envs and Gymnasium's toy-text grids) and returns the matplotlib figure.
# Below: the global interest `I` computed before each skill was chosen, the subgoal marked
# with a star. Blank (grey) cells are no candidates: babbling left them fewer than
# `min_visits` times (holes and the goal end the episode). Known subgoals are excluded
# from the next choice, so each iteration picks a new one.

# %%
fig = plot_interest_map(env, agent.records[0].interest, options.subgoals[:1],
                        title="I before the first skill")
show(fig)

layout = grid_layout(env)
fig, axes = plt.subplots(1, len(agent.records), figsize=(3.2 * len(agent.records), 3.2))
for ax, rec in zip(np.atleast_1d(axes), agent.records):
    ax.imshow(np.ma.masked_invalid(grid_values(layout, rec.interest)), cmap="viridis")
    if rec.subgoal is not None:
        r, c = layout[1][rec.subgoal]
        ax.plot(c, r, "r*", markersize=16, markeredgecolor="white")
    ax.set_title(f"iteration {rec.iteration}: subgoal {rec.subgoal}", fontsize=9)
    ax.set_xticks([]), ax.set_yticks([])
show(fig)

# %% [markdown]
# ## 4. An option is one more action
#
# An `Option` has a policy over the actions that existed before it (`policy[s]`, an action
# id), an initiation set (`initiation[s]`: where it may start; SMILe's rule is the states
# most visited while it was learned) and terminates at its subgoal.
#
# `OptionsWrapper(env, options, gamma)` exposes `Discrete(n_primitive + n_options)`.
# Stepping an option runs it to termination (recursively through the options it calls) and
# returns one **SMDP transition**: the reward `sum_i gamma^i r_i` and, in `info`,
# `option_steps` (k), `option_discount` (gamma^k), `option` and `option_interrupted`. A
# learner must bootstrap with `gamma^k`, which `OptionQLearning` and `SMDPDQN` do.
# `action_masks()` says which actions are available (sb3-contrib's convention); picking an
# unavailable option raises `UnavailableOptionError`.

# %%
o = options[0]
print(o, "| subgoal", o.subgoal, "| may start in", np.flatnonzero(o.initiation).tolist())

task = OptionsWrapper(gym.make(ENV_ID, **ENV_KWARGS), options, gamma=0.95)
print(task.action_space, "= 4 primitives +", len(options), "options")
obs, _ = task.reset(seed=SEED)
mask = task.action_masks()
print("available in state", int(obs), ":", np.flatnonzero(mask).tolist())
a = int(np.flatnonzero(mask)[-1])  # the last available action (an option, if any is)
obs, reward, terminated, truncated, info = task.step(a)
keys = ("option", "option_steps", "option_discount", "option_interrupted")
print({k: info[k] for k in keys}, "-> state", int(obs))

# %% [markdown]
# ## 5. Save and load
#
# `options.save(path)` writes one versioned file; `OptionSet.load(path, env)` checks it
# against the env (primitive actions, state space) and fails with a clear error if it
# does not fit.

# %%
path = options.save("runs/quickstart/options")
loaded = OptionSet.load(path, gym.make(ENV_ID, **ENV_KWARGS))
print(path, loaded == options)


# %% [markdown]
# ## 6. Train on the task with the skills
#
# The task is FrozenLake's own reward (1 at the goal). `OptionQLearning` is tabular SMDP
# Q-learning (Eq. 3), by default with interruption, intra-option learning and greedy ties
# broken among primitives first (`OptionQLearning(task, **PAPER_LITERAL)`, from
# `smile_sb3.tabular`, is the paper's learner), shaped like an SB3 model:
# `learn(total_timesteps)` (decisions: an
# option execution counts as one, as one `env.step` does in SB3), `predict`, `save`,
# `load`, `q_table`; `num_primitive_steps` counts the env's own steps. We train one learner
# with primitives only and one with primitives + the SMILe options, same seed and number of
# decisions, then run the greedy policies. Compare them per **primitive step** (the
# paper's unit): an option decision costs several.

# %%
def greedy_success(model, env, episodes, seed):
    """Fraction of greedy episodes that reach the goal, and mean primitive steps."""
    wins, steps = 0, 0
    obs, _ = env.reset(seed=seed)
    for _ in range(episodes):
        done = False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, r, terminated, truncated, info = env.step(int(action))
            steps += info["option_steps"]
            done = terminated or truncated
        wins += r > 0
        obs, _ = env.reset()
    return wins / episodes, steps / episodes

models = {}
for name, opts in (("primitives", None), ("SMILe options", options)):
    task = OptionsWrapper(gym.make(ENV_ID, **ENV_KWARGS), opts, gamma=0.95)
    model = OptionQLearning(task, learning_rate=0.6, exploration_rate=0.2, gamma=0.95,
                            seed=SEED)
    model.learn(total_timesteps=B["train_decisions"])
    models[name] = model
    win, steps = greedy_success(model, task, B["eval_episodes"], SEED + 1)
    print(f"{name:14s}: {model.num_episodes} episodes, {model.num_primitive_steps} "
          f"primitive steps while learning; greedy policy reaches the goal in "
          f"{100 * win:.0f}% of episodes ({steps:.1f} primitive steps per episode)")

# %%
fig, ax = plt.subplots(figsize=(7, 3.5))
for name, model in models.items():
    x = np.cumsum(model.episode_lengths)  # primitive steps
    wins = (np.asarray(model.episode_returns) > 0).astype(float)
    w = max(1, len(wins) // 20)
    ax.plot(x[w - 1:], np.convolve(wins, np.ones(w) / w, mode="valid"), label=name)
ax.set_xlabel("primitive steps while learning")
ax.set_ylabel(f"success rate (moving average)")
ax.set_title("FrozenLake: epsilon-greedy learning curves", fontsize=10)
ax.legend()
show(fig)

# %% [markdown]
# Options are no free lunch: they change how the learner explores, and they pay off when
# their subgoals lie on the task's way (FrozenLake's interesting states are near the
# start, not at `G`) and cost primitive steps when they do not. One seed of a slippery
# world at one budget is noise: change `SEED` and `BUDGET` before concluding anything.
# Notebooks 02 and 03 measure the effect on the paper's worlds over many goals and seeds.

# %% [markdown]
# ## 7. In your own env
#
# - Make the env (`Discrete` actions, discrete observations, a `TimeLimit` inside), then
#   `options = SMILe(env, seed=0).develop(n_skills=K)` and `options.save(...)`; or from a
#   shell: `smile-sb3 develop --env YOUR/Env-v0 --skills K --out runs/dev`.
# - For a task: `OptionsWrapper(task_env, options, gamma=g)` with the *same* `g` as the
#   learner's, on the env stack `base -> TimeLimit -> Monitor -> OptionsWrapper` (the
#   `TimeLimit` then counts primitive steps).
# - Learners: `OptionQLearning` (tabular), `smile_sb3.smdp_dqn.SMDPDQN` (SB3's DQN with
#   `gamma^k` bootstraps and option masks; notebook 04), or sb3-contrib's `MaskablePPO`
#   (masks from `action_masks()`; its advantages discount by `gamma` per decision, an
#   approximation). Plain SB3 `DQN` does neither the masks nor `gamma^k`.
# - Progress and TensorBoard: `agent.develop(K, callback=TensorBoardDevelopmentCallback(dir))`
#   and `model.learn(..., callback=OptionStatsCallback())` (notebook 04).
# - Notebooks 02 and 03 reproduce the paper's two experiments at small budgets.
