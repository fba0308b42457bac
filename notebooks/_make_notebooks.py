"""Write the example notebooks (``notebooks/*.ipynb``) from the cell sources below.

The notebooks are stored without outputs; this script is their source of truth, so that they
can be reviewed as code and regenerated reproducibly::

    python notebooks/_make_notebooks.py          # rewrite the .ipynb files
    python notebooks/_make_notebooks.py --check  # exit 1 if a .ipynb file is out of date

``tests/test_notebooks.py`` checks that the committed files match this script, that they have
no outputs, and executes each of them at its small budget.
"""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

HERE = Path(__file__).resolve().parent


def md(text: str) -> nbformat.NotebookNode:
    return new_markdown_cell(textwrap.dedent(text).strip("\n"))


def code(text: str, *tags: str) -> nbformat.NotebookNode:
    cell = new_code_cell(textwrap.dedent(text).strip("\n"))
    if tags:
        cell.metadata["tags"] = list(tags)
    return cell


def params(text: str) -> nbformat.NotebookNode:
    """The parameter cell (papermill's ``parameters`` tag): the only cell a user edits."""
    return code(text, "parameters")


# ----------------------------------------------------------------------------------------------
# 01 quickstart
# ----------------------------------------------------------------------------------------------
QUICKSTART = [
    md(
        """
        # SMILe quickstart: skills for your own discrete env

        **SMILe** (Self-Motivated Incremental Learning; Bonarini, Lazaric & Restelli, SAB 2006)
        runs *before* there is a task. An agent with no reward

        1. **babbles**: acts at random with the actions it has, and counts the transitions it
           sees (an empirical model `P` of the env, over state ids);
        2. **is motivated**: computes how *interesting* each state is, a local measure `rho`
           (Eq. 1) propagated through the model by a Bellman-like equation,
           `I = rho + gamma P I` (Eq. 2), and picks the most interesting state as a *subgoal*;
        3. **acquires a skill**: learns, by SMDP Q-learning (Eq. 3), an *option* that reaches the
           subgoal, adds it to its repertoire, and starts again, now babbling with the new option
           too (later options call earlier ones).

        For an SB3 user the result is simple: an `OptionSet` that
        `OptionsWrapper(env, options)` turns into extra actions, `Discrete(n_primitive +
        n_options)`. Any learner that takes a `Discrete` action space can then use the skills:
        the tabular `OptionQLearning` here, `SMDPDQN` in notebook 04.

        This notebook does the whole loop on Gymnasium's `FrozenLake-v1` in a few seconds.
        Change `BUDGET` below to `"full"` for SMILe's default budgets.
        """
    ),
    params(
        """
        BUDGET = "small"  # "small": seconds (what the tests run); "full": SMILe's defaults
        SEED = 0
        """
    ),
    code(
        """
        BUDGETS = {
            "small": dict(n_skills=3, babbling_episodes=20, acquisition_episodes=100,
                          train_decisions=10_000, eval_episodes=200),
            "full": dict(n_skills=4, babbling_episodes=50, acquisition_episodes=200,
                         train_decisions=50_000, eval_episodes=1000),
        }
        B = BUDGETS[BUDGET]

        %matplotlib inline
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
        """
    ),
    md(
        """
        ## 1. The environment: discrete states, `Discrete` actions

        SMILe models the env as a Markov chain over *state ids*, so it needs a discrete
        observation space (`Discrete`, `MultiDiscrete`, `Tuple`/`Dict` of `Discrete`, or an
        integer `Box`) and a `Discrete` action space. `StateIndexer` is the bijection between
        observations and ids; for anything else (e.g. a float `Box`) you get a `TypeError`
        telling you to discretise first. Keep a `TimeLimit` inside: babbling episodes end on
        truncation too (`gym.make` adds one for registered envs).

        FrozenLake: reach the goal `G` from the start `S` on slippery ice (a move goes the
        intended way with probability 1/3 only, else sideways); a hole `H` ends the episode.
        """
    ),
    code(
        """
        env = gym.make(ENV_ID, **ENV_KWARGS)
        print("\\n".join(row.tobytes().decode() for row in env.unwrapped.desc))
        indexer = StateIndexer(env.observation_space)
        obs, _ = env.reset(seed=SEED)
        print(env.observation_space, env.action_space, "->", indexer.n_states, "state ids;",
              "obs", obs, "is state", indexer.index(obs))
        """
    ),
    md(
        """
        ## 2. Development: `SMILe(env).develop(n_skills)`

        `SMILe` takes the env and a seed (every random number flows from it: same seed, same
        skills). Its keyword arguments are the knobs of the three phases; the main ones:

        - babbling: `babbling_episodes`, `babbling_episode_steps`;
        - motivating: `local_interest` (`"smile"`: Eq. 1), `interest_gamma` (Eq. 2),
          `min_visits`, `min_prominence`;
        - acquisition: `acquisition_episodes`, `acquisition_episode_steps`, `learning_rate`,
          `exploration_rate`, `gamma`, `skill_learner` (e.g. `DQNSkillLearner`);
        - the new option: `initiation_rule`, `initiation_coverage`, `max_option_steps`.

        Below `min_prominence` the interest is "flat" (nothing stands out): SMILe babbles again,
        and stops developing after `max_repeated_babbling` flat phases in a row.

        The env's own reward is ignored: the skill to a subgoal is learned with an intrinsic
        reward of 1 on arrival (`SubgoalRewardWrapper`). `agent.records` holds one record per
        iteration (interest vectors, subgoal, steps per phase, babbling counts).
        """
    ),
    code(
        """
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
        """
    ),
    md(
        """
        ## 3. Where is it interesting? The interest maps

        `plot_interest_map(env, interest, subgoals)` draws a per-state vector on a grid world
        (this package's envs and Gymnasium's toy-text grids) and returns the matplotlib figure.
        Below: the global interest `I` computed before each skill was chosen, the subgoal marked
        with a star. Blank (grey) cells are no candidates: babbling left them fewer than
        `min_visits` times (holes and the goal end the episode). Known subgoals are excluded
        from the next choice, so each iteration picks a new one.
        """
    ),
    code(
        """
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
        """
    ),
    md(
        """
        ## 4. An option is one more action

        An `Option` has a policy over the actions that existed before it (`policy[s]`, an action
        id), an initiation set (`initiation[s]`: where it may start; SMILe's rule is the states
        most visited while it was learned) and terminates at its subgoal.

        `OptionsWrapper(env, options, gamma)` exposes `Discrete(n_primitive + n_options)`.
        Stepping an option runs it to termination (recursively through the options it calls) and
        returns one **SMDP transition**: the reward `sum_i gamma^i r_i` and, in `info`,
        `option_steps` (k), `option_discount` (gamma^k), `option` and `option_interrupted`. A
        learner must bootstrap with `gamma^k`, which `OptionQLearning` and `SMDPDQN` do.
        `action_masks()` says which actions are available (sb3-contrib's convention); picking an
        unavailable option raises `UnavailableOptionError`.
        """
    ),
    code(
        """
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
        """
    ),
    md(
        """
        ## 5. Save and load

        `options.save(path)` writes one versioned file; `OptionSet.load(path, env)` checks it
        against the env (primitive actions, state space) and fails with a clear error if it
        does not fit.
        """
    ),
    code(
        """
        path = options.save("runs/quickstart/options")
        loaded = OptionSet.load(path, gym.make(ENV_ID, **ENV_KWARGS))
        print(path, loaded == options)
        """
    ),
    md(
        """
        ## 6. Train on the task with the skills

        The task is FrozenLake's own reward (1 at the goal). `OptionQLearning` is tabular SMDP
        Q-learning (Eq. 3), by default with interruption, intra-option learning and greedy ties
        broken among primitives first (`OptionQLearning(task, **PAPER_LITERAL)`, from
        `smile_sb3.tabular`, is the paper's learner), shaped like an SB3 model:
        `learn(total_timesteps)` (decisions: an
        option execution counts as one, as one `env.step` does in SB3), `predict`, `save`,
        `load`, `q_table`; `num_primitive_steps` counts the env's own steps. We train one learner
        with primitives only and one with primitives + the SMILe options, same seed and number of
        decisions, then run the greedy policies. Compare them per **primitive step** (the
        paper's unit): an option decision costs several.
        """
    ),
    code(
        """
        def greedy_success(model, env, episodes, seed):
            \"\"\"Fraction of greedy episodes that reach the goal, and mean primitive steps.\"\"\"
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
        """
    ),
    code(
        """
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
        """
    ),
    md(
        """
        Options are no free lunch: they change how the learner explores, and they pay off when
        their subgoals lie on the task's way (FrozenLake's interesting states are near the
        start, not at `G`) and cost primitive steps when they do not. One seed of a slippery
        world at one budget is noise: change `SEED` and `BUDGET` before concluding anything.
        Notebooks 02 and 03 measure the effect on the paper's worlds over many goals and seeds.
        """
    ),
    md(
        """
        ## 7. In your own env

        - Make the env (`Discrete` actions, discrete observations, a `TimeLimit` inside), then
          `options = SMILe(env, seed=0).develop(n_skills=K)` and `options.save(...)`; or from a
          shell: `smile-sb3 develop --env YOUR/Env-v0 --skills K --out runs/dev`.
        - For a task: `OptionsWrapper(task_env, options, gamma=g)` with the *same* `g` as the
          learner's, on the env stack `base -> TimeLimit -> Monitor -> OptionsWrapper` (the
          `TimeLimit` then counts primitive steps).
        - Learners: `OptionQLearning` (tabular), `smile_sb3.smdp_dqn.SMDPDQN` (SB3's DQN with
          `gamma^k` bootstraps and option masks; notebook 04), or sb3-contrib's `MaskablePPO`
          (masks from `action_masks()`; its advantages discount by `gamma` per decision, an
          approximation). Plain SB3 `DQN` does neither the masks nor `gamma^k`.
        - Progress and TensorBoard: `agent.develop(K, callback=TensorBoardDevelopmentCallback(dir))`
          and `model.learn(..., callback=OptionStatsCallback())` (notebook 04).
        - Notebooks 02 and 03 reproduce the paper's two experiments at small budgets.
        """
    ),
]

# ----------------------------------------------------------------------------------------------
# 02 Four-Room
# ----------------------------------------------------------------------------------------------
FOUR_ROOM = [
    md(
        """
        # Four-Room: SMILe's Table 1 and Fig. 3 at a small budget

        The paper's first experiment (§4.1) uses the four-room grid of Sutton, Precup & Singh
        (1999): 104 cells, actions down/right/up/left that fail with probability 0.3 (then a
        random neighbour). SMILe develops **four skills** with no task. Then, for many random
        goal cells, Q-learning learns to reach the goal from the top-left corner for 100 episodes,

        - with primitives only (*Q-Learning*),
        - with primitives + four options to *random* goal cells (*Random*), learned with the same
          acquisition procedure and budget,
        - with primitives + the four SMILe options (*SMILe*),

        and the sum of primitive steps over the 100 episodes is recorded (Table 1: mean and max
        over goals). Fig. 3 shows where SMILe put its subgoals over many development runs.

        Part 1 watches one development run; part 2 runs the protocol,
        `smile_sb3.experiments.four_room.run(FourRoomConfig(...))` (also
        `smile-sb3 reproduce four-room`). At `BUDGET = "small"` it uses a handful of goals and
        seeds, so its numbers are noisy; `"paper"` is the paper's 1000 goals (minutes, with all
        CPUs).
        """
    ),
    params(
        """
        BUDGET = "small"  # "small" (the tests, under a minute), "medium", "paper"
        SEED = 0
        """
    ),
    code(
        """
        BUDGETS = {
            "small": dict(goals=10, seeds=2, density_runs=4, jobs=1),
            "medium": dict(goals=200, seeds=3, density_runs=20, jobs=0),
            "paper": dict(goals=1000, seeds=5, density_runs=100, jobs=0),
        }
        B = BUDGETS[BUDGET]

        %matplotlib inline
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
        """
    ),
    md(
        """
        ## 1. One development run, iteration by iteration

        `SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=...)` with its defaults (the protocol's
        development too): 50 babbling episodes of up to 1000 decisions, 200 acquisition episodes.
        In each iteration SMILe babbles with the options it has, builds the empirical model `P`
        over the visited states, computes the local interest `rho` (Eq. 1) and the global
        interest `I = rho + 0.9 P I` (Eq. 2), and learns an option to `argmax I` (known subgoals
        excluded). Because the next babbling phase uses the new option, the visit statistics,
        and so the interest, change from one iteration to the next.
        """
    ),
    code(
        """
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
        """
    ),
    md(
        """
        What an option does where it may start: its greedy choice in each state of its
        initiation set (arrows: primitives; `o1`, `o2`, ...: a call to an earlier option).
        """
    ),
    code(
        """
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
        """
    ),
    md(
        """
        ## 2. The protocol: Table 1, Fig. 3 and learning curves

        `FourRoomConfig` is a dataclass with one documented field per choice (its defaults are
        the paper's protocol, except the task learner, which follows `OptionQLearning`'s
        defaults: `paper_literal=True` gives the paper's); `run(cfg)` develops the SMILe and
        Random option sets, draws the
        goals, runs every (seed, goal, method) task with a seed derived from
        `(seed, dev seed, goal, method)` (results do not depend on `jobs`), and writes
        `results.json`, `table.md` and option files to `cfg.out`. Here the figures are drawn
        inline from the returned results instead of PNG files.
        """
    ),
    code(
        """
        cfg = FourRoomConfig(**B, seed=SEED, out="runs/four_room", figures=False, progress=False)
        results = run(cfg)
        display(Markdown(format_table(results)))
        t = results["timing"]
        print(f"{t['wall_s']:.1f} s: development {t['development_s']:.1f} s, "
              f"{t['task_primitive_steps']:,} task primitive steps in {t['tasks_s']:.1f} s")
        """
    ),
    md(
        """
        **Fig. 3**: how often each cell was chosen as a subgoal over `density_runs` development
        runs (left: all skills; right: per skill). The paper reports subgoals in the middle of
        the rooms.
        """
    ),
    code(
        """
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
        """
    ),
    md(
        """
        **Learning curves**: primitive steps per episode over the 100 episodes of a task, mean
        over goals and development seeds (band: 25-75% of the goals). Table 1's means are the
        areas under the mean curves.
        """
    ),
    code(
        """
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
        """
    ),
    md(
        """
        ## Reading the result

        - Table 1 sets the three methods side by side with the paper's numbers; with
          `BUDGET = "small"` the confidence intervals are wide (two development seeds, ten
          goals): run `"medium"` or `"paper"` before concluding anything.
        - Options help a task when they take the agent, in one decision, to places it must pass
          through anyway (hallways, room centres); options that lead away from the goal, or that
          are offered in states where they are useless, cost primitive steps while the learner
          explores them. The *Random* baseline isolates that effect: same number of options,
          same acquisition budget, subgoals chosen without interest.
        - Knobs worth varying (all `FourRoomConfig` fields, also CLI flags): `initiation`
          (`"learned"` or `"all"`), `local_interest` (`smile`, `entropy`, `controllability`),
          `acquisition_episodes`, `step_cap`, `goal_set`, `map` (`"10x10"` or your own ASCII
          map).
        """
    ),
]

# ----------------------------------------------------------------------------------------------
# 03 Playworld
# ----------------------------------------------------------------------------------------------
PLAYWORLD = [
    md(
        """
        # Playworld: salient events, skills and five tasks (SMILe Fig. 5-7, small)

        The paper's second experiment (§4.2) is a robot playroom after Stout, Konidaris & Barto
        (2005): two rooms and a door; in the left room a light panel and a door panel, in the
        right room a charger. In the dark every action fails with probability 0.2, the door is
        not perceived and the door panel does nothing. Salient events: light on/off, door
        open/close, charge.

        SMILe develops skills with no reward (stage one); then two Q-learners face five tasks in
        turn, 1,000 episodes each, without restarting (stage two): one with the three primitives,
        one with primitives + SMILe's options. The paper's story: the events babbling produces
        change as skills accumulate (Fig. 5); with options each new task is learned faster
        (Fig. 6), so that SMILe's total, development included, soon falls below Q-learning's
        (Fig. 7).

        This notebook shows the env and its events, one babbling / motivating phase by hand,
        then the protocol of `smile_sb3.experiments.playworld` at a small budget. Which facts
        are the paper's and which are ours is documented on `PlayworldEnv` and in the module.
        """
    ),
    params(
        """
        BUDGET = "small"  # "small" (the tests, under a minute), "paper" (the paper's budget)
        SEED = 0
        """
    ),
    code(
        """
        BUDGETS = {
            "small": dict(seeds=2, max_skills=5, babbling_episodes=20, acquisition_episodes=100,
                          task_episodes=60, episode_step_cap=2000),
            "paper": dict(seeds=5),  # PlayworldConfig's defaults: 6 skills, 1,000 episodes per task
        }
        B = BUDGETS[BUDGET]

        %matplotlib inline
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
        """
    ),
    md(
        """
        ## 1. The env, its observations and its events

        The observation is `[x, y, orientation, light, door, charge]` (`MultiDiscrete`);
        `StateIndexer` numbers it mixed-radix, so SMILe and tabular learners see one state id.
        `info["events"]` lists the salient events of each step; `describe_state(obs)` reads an
        observation aloud. `set_task(k)` (tasks 1-5) switches the reward between episodes.
        """
    ),
    code(
        """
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
        """
    ),
    md(
        """
        ## 2. One babbling and motivating phase, by hand

        `develop()` repeats three public steps, which you can also call yourself:
        `agent.babble(seed, record)` returns the decision-level `TransitionModel` (and fills the
        record, including `record.events`, the counts of `info["events"]`);
        `agent.motivate(model, record)` returns the subgoal (or `None` when the interest is
        flat); `agent.acquire(subgoal, seed, record)` learns the option.
        """
    ),
    code(
        """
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
        """
    ),
    md(
        """
        ## 3. The protocol: stage one and stage two, a few seeds

        `PlayworldConfig` holds every choice (defaults: the paper's, plus documented choices of
        ours, e.g. `option_rule="learned"`: an option starts and runs only where its acquisition
        learned a value, and stage two's learners with `OptionQLearning`'s defaults;
        `paper_literal=True` gives the paper's). `run_seed((cfg, i))` does one full run and returns a JSON-able dict;
        `run(cfg)` runs `cfg.seeds` of them (in parallel with `jobs`), writes `results.json`,
        `summary.md` and the figures (also `smile-sb3 reproduce playworld`). Here we call
        `run_seed` and draw the figures inline.
        """
    ),
    code(
        """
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
        """
    ),
    md(
        """
        **Events per babbling phase** (run 0): what random play with the skills of the moment
        produces. The paper's Fig. 5 shows the shift: at first mostly light switching, which
        random actions find; door and charge events need a sequence of them (light on, door
        panel, through the door, to the charger) and become frequent only once skills make the
        steps cheap. **Fig. 5**: the events of two babbling phases on a time axis of primitive
        steps.
        """
    ),
    code(
        """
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
        """
    ),
    md(
        """
        **Fig. 6**: primitive steps per stage-two episode (moving average within each task),
        mean over seeds. **Fig. 7**: total primitive steps; SMILe's starts at its stage-one
        (development) steps.
        """
    ),
    code(
        """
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
        """
    ),
    md(
        """
        ## 4. Stage two yourself: the skills on a new task

        `run_seed` returns the options as bytes (`"_options"`; `run` writes them to
        `seed_<i>/options.zip`). With `option_rule="learned"` each option also stores the states
        where it stops because it learned nothing there (`option.termination`), and loading
        restores them. Then it is the quickstart's
        recipe: `OptionsWrapper(TimeLimit(PlayworldEnv(task=k), cap), options, gamma)` and any
        learner; `env.get_wrapper_attr("set_task")(k2)` switches to the next task and keeps the
        learner's `Q`.
        """
    ),
    code(
        """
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
        """
    ),
]

# ----------------------------------------------------------------------------------------------
# 04 SB3 DQN and TensorBoard
# ----------------------------------------------------------------------------------------------
SB3_DQN = [
    md(
        """
        # SMILe options with SB3: `SMDPDQN`, `OptionStatsCallback` and TensorBoard

        Tabular Q-learning is the paper's learner; for larger observation spaces you want
        function approximation. `smile_sb3.smdp_dqn.SMDPDQN` is SB3's `DQN` with two changes
        that options need:

        - **`gamma^k` bootstraps**: an option that ran `k` primitive steps is one transition
          whose target is `r~ + gamma^k max Q(s', .)`. The replay buffer
          (`SMDPReplayBuffer`) reads `info["option_steps"]` and fills SB3's per-sample
          `discounts`; `DQN.train` is untouched.
        - **masks**: epsilon-greedy exploration, the greedy choice and the target's max only
          consider available actions (`env.action_masks()`), so an option is never picked
          outside its initiation set.

        Everything else is DQN: same hyperparameters, `learn`, `predict`, `save`, `load`,
        callbacks and `tensorboard_log`. This notebook develops SMILe options on Four-Room
        (logging the development to TensorBoard), trains SMDPDQN with and without them on a
        goal, logs option statistics with `OptionStatsCallback`, then reads the TensorBoard
        event files back and plots a few scalars (no TensorBoard server needed; to browse them:
        `tensorboard --logdir runs/tb`).
        """
    ),
    params(
        """
        BUDGET = "small"  # "small" (the tests, about half a minute on a laptop CPU), "full"
        SEED = 0
        """
    ),
    code(
        """
        BUDGETS = {
            "small": dict(timesteps=2_000, learning_starts=300, train_freq=8, eval_episodes=5),
            "full": dict(timesteps=50_000, learning_starts=1_000, train_freq=4, eval_episodes=50),
        }
        B = BUDGETS[BUDGET]
        GAMMA = 0.95  # the options' reward sums and the learner's discount must agree
        GOAL = 103    # the bottom-right cell of Four-Room (the start is the top-left one)
        TB_DIR = "runs/tb"

        %matplotlib inline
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
        """
    ),
    md(
        """
        ## 1. Develop options, with the development in TensorBoard

        Tabular development is fast on Four-Room. `TensorBoardDevelopmentCallback(log_dir)`
        writes one step per iteration: subgoal, prominence, steps per phase, interest histograms
        and, for grid worlds, the interest map as an image. (To learn the skills themselves with
        a network, pass `skill_learner=DQNSkillLearner(total_timesteps=...)` from
        `smile_sb3.smdp_dqn`; the options are then `NetworkOption`s that save and load the same
        way.)
        """
    ),
    code(
        """
        agent = SMILe(gym.make("smile_sb3/FourRoom-v0"), seed=SEED)
        options = agent.develop(
            n_skills=4, callback=TensorBoardDevelopmentCallback(f"{TB_DIR}/development")
        )
        room = FourRoomEnv()
        print(options, "cells", [room.cell(s) for s in options.subgoals])
        """
    ),
    md(
        """
        ## 2. The task env: `base -> TimeLimit -> Monitor -> OptionsWrapper`

        `TimeLimit` inside counts primitive steps, `Monitor` records the true episode returns
        and lengths (in primitive steps), `OptionsWrapper` adds the options. Without options the
        same stack gives primitives only (what the baseline uses).
        """
    ),
    code(
        """
        def make_env(opts):
            return OptionsWrapper(Monitor(TimeLimit(FourRoomEnv(goal=GOAL), 500)), opts,
                                  gamma=GAMMA)

        env = make_env(options)
        obs, _ = env.reset(seed=SEED)
        print(env.action_space, "| available at the start:", np.flatnonzero(env.action_masks()))
        """
    ),
    md(
        """
        ## 3. Train SMDPDQN with `OptionStatsCallback`

        `OptionStatsCallback` reads what `OptionsWrapper` puts in `info` and logs, under
        `options/`, the primitive steps so far, the share of decisions that ran an option, the
        mean option duration, how often options were interrupted, the usage of each option and
        the episode returns and lengths (decisions and primitive steps). With `tensorboard_log`
        set, it all lands in the run's event file next to SB3's `rollout/` and `train/` scalars.
        `total_timesteps` counts decisions, as in SB3.
        """
    ),
    code(
        """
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
        """
    ),
    md(
        """
        (A warning above about `info['action_mask']`, if any, comes from the primitives-only
        run: `OptionsWrapper` reports the final state's mask there only when it has options;
        with none, every action is always available, so the bootstrap is right anyway.)

        Greedy evaluation: pass the masks to `predict` (`action_masks=env.action_masks()`), as
        with sb3-contrib's maskable algorithms. The `Monitor` inside gives the episode length in
        primitive steps.
        """
    ),
    code(
        """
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
        """
    ),
    md(
        """
        ## 4. Read the TensorBoard event files back

        `EventAccumulator` (from the `tensorboard` package) loads an event folder; `Tags()` lists
        what is there and `Scalars(tag)` returns `(wall_time, step, value)` events. SB3 names a
        run `<tb_log_name>_<n>`; the development callback wrote to `runs/tb/development`.
        """
    ),
    code(
        """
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
        """
    ),
    code(
        """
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
        """
    ),
    md(
        """
        ## The same from the command line

        ```bash
        smile-sb3 develop --env smile_sb3/FourRoom-v0 --skills 4 --out runs/fr
        smile-sb3 train --algo smdp-dqn --env smile_sb3/FourRoom-v0 --env-kwargs goal=103 \\
            --options runs/fr/options.zip --timesteps 50000 --tensorboard runs/tb --save runs/fr/dqn
        tensorboard --logdir runs/tb
        ```

        (`smile-sb3 train --help` lists the flags, e.g. `--hyperparams learning_rate=3e-4`;
        `--algo ppo` uses sb3-contrib's `MaskablePPO` when options are given.)
        """
    ),
]

NOTEBOOKS = {
    "01_quickstart.ipynb": QUICKSTART,
    "02_four_room.ipynb": FOUR_ROOM,
    "03_playworld.ipynb": PLAYWORLD,
    "04_sb3_dqn_tensorboard.ipynb": SB3_DQN,
}


def build() -> dict[str, nbformat.NotebookNode]:
    """The notebooks, by file name, without outputs."""
    out = {}
    for name, cells in NOTEBOOKS.items():
        nb = new_notebook(cells=[nbformat.from_dict(c) for c in cells])
        nb.metadata["kernelspec"] = {
            "display_name": "Python 3 (ipykernel)",
            "language": "python",
            "name": "python3",
        }
        nb.metadata["language_info"] = {"name": "python"}
        for i, cell in enumerate(nb.cells):
            cell["id"] = f"{name.split('_')[0]}-{i:02d}"  # stable ids: reproducible files
        nbformat.validate(nb)
        out[name] = nb
    return out


def dumps(nb: nbformat.NotebookNode) -> str:
    return nbformat.writes(nb) + "\n"


def main(argv: list[str]) -> int:
    check = "--check" in argv
    stale = []
    for name, nb in build().items():
        path = HERE / name
        text = dumps(nb)
        if check:
            if not path.exists() or path.read_text(encoding="utf-8") != text:
                stale.append(name)
        else:
            path.write_text(text, encoding="utf-8")
            print(f"wrote {path}")
    if stale:
        print(f"out of date (run python notebooks/_make_notebooks.py): {', '.join(stale)}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
