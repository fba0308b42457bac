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
# # SMILe options with SB3: `SMDPDQN`, `OptionStatsCallback` and TensorBoard
#
# Tabular Q-learning is the paper's learner; for larger observation spaces you want
# function approximation. `smile_sb3.smdp_dqn.SMDPDQN` is SB3's `DQN` with two changes
# that options need:
#
# - **`gamma^k` bootstraps**: an option that ran `k` primitive steps is one transition
#   whose target is `r~ + gamma^k max Q(s', .)`. The replay buffer
#   (`SMDPReplayBuffer`) reads `info["option_steps"]` and fills SB3's per-sample
#   `discounts`; `DQN.train` is untouched.
# - **masks**: epsilon-greedy exploration, the greedy choice and the target's max only
#   consider available actions (`env.action_masks()`), so an option is never picked
#   outside its initiation set.
#
# Everything else is DQN: same hyperparameters, `learn`, `predict`, `save`, `load`,
# callbacks and `tensorboard_log`. This notebook develops SMILe options on Four-Room
# (logging the development to TensorBoard), trains SMDPDQN with and without them on a
# goal, logs option statistics with `OptionStatsCallback`, then reads the TensorBoard
# event files back and plots a few scalars (no TensorBoard server needed; to browse them:
# `tensorboard --logdir runs/tb`).

# %% tags=["parameters"]
BUDGET = "small"  # "small" (the tests, about half a minute on a laptop CPU), "full"
SEED = 0

# %%
BUDGETS = {
    "small": dict(timesteps=2_000, learning_starts=300, train_freq=8, eval_episodes=5),
    "full": dict(timesteps=50_000, learning_starts=1_000, train_freq=4, eval_episodes=50),
}
B = BUDGETS[BUDGET]
GAMMA = 0.95  # the options' reward sums and the learner's discount must agree
GOAL = 103    # the bottom-right cell of Four-Room (the start is the top-left one)
TB_DIR = "runs/tb"

# %matplotlib inline
import io
from pathlib import Path

import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np
from IPython.display import display
from gymnasium.wrappers import TimeLimit
from stable_baselines3.common.monitor import Monitor
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

import smile_sb3
from smile_sb3 import OptionsWrapper, SMILe
from smile_sb3.callbacks import OptionStatsCallback, TensorBoardDevelopmentCallback
from smile_sb3.envs import FourRoomEnv
from smile_sb3.smdp_dqn import SMDPDQN


def show(fig):
    # display a figure and close it, whatever the matplotlib backend (smile_sb3's
    # plotting helpers select the non-interactive Agg one, where plt.show() shows nothing)
    display(fig)
    plt.close(fig)


# %% [markdown]
# ## 1. Develop options, with the development in TensorBoard
#
# Tabular development is fast on Four-Room. `TensorBoardDevelopmentCallback(log_dir)`
# writes one step per iteration: subgoal, prominence, steps per phase, interest histograms
# and, for grid worlds, the interest map as an image. (To learn the skills themselves with
# a network, pass `skill_learner=DQNSkillLearner(total_timesteps=...)` from
# `smile_sb3.skills`; the options are then `NetworkOption`s that save and load the same
# way.)

# %%
agent = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=SEED)
options = agent.develop(
    n_skills=4, callback=TensorBoardDevelopmentCallback(f"{TB_DIR}/development")
)
room = FourRoomEnv()
print(options, "cells", [room.cell(s) for s in options.subgoals])


# %% [markdown]
# ## 2. The task env: `base -> TimeLimit -> Monitor -> OptionsWrapper`
#
# `TimeLimit` inside counts primitive steps, `Monitor` records the true episode returns
# and lengths (in primitive steps), `OptionsWrapper` adds the options. Without options the
# same stack gives primitives only (what the baseline uses).

# %%
def make_env(opts):
    return OptionsWrapper(Monitor(TimeLimit(FourRoomEnv(goal=GOAL), 500)), opts,
                          gamma=GAMMA)

env = make_env(options)
obs, _ = env.reset(seed=SEED)
print(env.action_space, "| available at the start:", np.flatnonzero(env.action_masks()))

# %% [markdown]
# ## 3. Train SMDPDQN with `OptionStatsCallback`
#
# `OptionStatsCallback` reads what `OptionsWrapper` puts in `info` and logs, under
# `options/`, the primitive steps so far, the share of decisions that ran an option, the
# mean option duration, how often options were interrupted, the usage of each option and
# the episode returns and lengths (decisions and primitive steps). With `tensorboard_log`
# set, it all lands in the run's event file next to SB3's `rollout/` and `train/` scalars.
# `total_timesteps` counts decisions, as in SB3.

# %%
hyper = dict(learning_rate=1e-3, buffer_size=20_000, learning_starts=B["learning_starts"],
             batch_size=32, train_freq=B["train_freq"], target_update_interval=250,
             exploration_fraction=0.5, exploration_final_eps=0.05,
             policy_kwargs=dict(net_arch=[64]))
models, stats = {}, {}
for name, opts in (("primitives", None), ("smile_options", options)):
    env = make_env(opts)
    stats[name] = OptionStatsCallback(window=200, hist_freq=500)
    models[name] = SMDPDQN("MlpPolicy", env, gamma=GAMMA, seed=SEED, device="cpu",
                           tensorboard_log=TB_DIR, **hyper)
    models[name].learn(B["timesteps"], callback=stats[name], tb_log_name=name,
                       log_interval=4)
    s = stats[name]
    print(f"{name:14s}: {s.decisions} decisions = {s.primitive_steps} primitive steps, "
          f"{len(s.episode_returns)} episodes; usage {dict(sorted(s.usage.items()))} "
          f"(-1: primitives, j: option j)")

# %% [markdown]
# (A warning above about `info['action_mask']`, if any, comes from the primitives-only
# run: `OptionsWrapper` reports the final state's mask there only when it has options;
# with none, every action is always available, so the bootstrap is right anyway.)
#
# Greedy evaluation: pass the masks to `predict` (`action_masks=env.action_masks()`), as
# with sb3-contrib's maskable algorithms. The `Monitor` inside gives the episode length in
# primitive steps.

# %%
for name, model in models.items():
    env = make_env(options if name == "smile_options" else None)
    obs, _ = env.reset(seed=SEED + 1)
    done_eps = 0
    while done_eps < B["eval_episodes"]:
        action, _ = model.predict(obs, deterministic=True, action_masks=env.action_masks())
        obs, _, terminated, truncated, _ = env.step(int(action))
        if terminated or truncated:
            done_eps += 1
            obs, _ = env.reset()
    monitor = env.get_wrapper_attr("get_episode_lengths")()
    rewards = env.get_wrapper_attr("get_episode_rewards")()
    print(f"{name:14s}: greedy success {np.mean(rewards):.0%}, "
          f"mean episode length {np.mean(monitor):.0f} primitive steps (cap 500)")

models["smile_options"].save("runs/smdp_dqn_four_room")
reloaded = SMDPDQN.load("runs/smdp_dqn_four_room", env=make_env(options), device="cpu")
print("reloaded:", type(reloaded).__name__, reloaded.action_space)


# %% [markdown]
# ## 4. Read the TensorBoard event files back
#
# `EventAccumulator` (from the `tensorboard` package) loads an event folder; `Tags()` lists
# what is there and `Scalars(tag)` returns `(wall_time, step, value)` events. SB3 names a
# run `<tb_log_name>_<n>`; the development callback wrote to `runs/tb/development`.

# %%
def load(run_dir):
    ea = EventAccumulator(str(run_dir), size_guidance={"scalars": 0, "images": 0})
    ea.Reload()
    return ea

runs = {p.name: load(p) for p in sorted(Path(TB_DIR).iterdir()) if p.is_dir()}
for name, ea in runs.items():
    print(f"{name}: {len(ea.Tags()['scalars'])} scalar tags, e.g.",
          sorted(ea.Tags()["scalars"])[:6], "| images:", ea.Tags()["images"])

dev = runs["development"]
print("subgoal per iteration:",
      [(e.step, int(e.value)) for e in dev.Scalars("development/subgoal")])
print("acquisition primitive steps:",
      [(e.step, int(e.value)) for e in dev.Scalars("steps/acquisition_primitive")])

# %%
train_runs = {k: v for k, v in runs.items() if k != "development"}
tags = ["options/ep_primitive_steps", "rollout/ep_rew_mean", "options/option_fraction"]
fig, axes = plt.subplots(1, len(tags) + 1, figsize=(16, 3.5))
for ax, tag in zip(axes, tags):
    for name, ea in train_runs.items():
        if tag in ea.Tags()["scalars"]:
            ev = ea.Scalars(tag)
            ax.plot([e.step for e in ev], [e.value for e in ev], marker=".", label=name)
    ax.set_title(tag, fontsize=9)
    ax.set_xlabel("decisions")
    ax.legend(fontsize=7)
img = dev.Images("interest/map")[0]  # the first iteration's interest map (PNG bytes)
axes[-1].imshow(plt.imread(io.BytesIO(img.encoded_image_string)))
axes[-1].set_title(f"interest/map, iteration {img.step}", fontsize=9)
axes[-1].axis("off")
fig.tight_layout()
show(fig)

# %% [markdown]
# ## The same from the command line
#
# ```bash
# smile-sb3 develop --env smile_sb3/FourRoom-v0 --skills 4 --out runs/fr
# smile-sb3 train --algo smdp-dqn --env smile_sb3/FourRoom-v0 --env-kwargs goal=103 \
#     --options runs/fr/options.zip --timesteps 50000 --tensorboard runs/tb --save runs/fr/dqn
# tensorboard --logdir runs/tb
# ```
#
# (`smile-sb3 train --help` lists the flags, e.g. `--hyperparams learning_rate=3e-4`;
# `--algo ppo` uses sb3-contrib's `MaskablePPO` when options are given.)
