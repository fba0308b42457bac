"""The SMILe paper's experimental protocols (Four-Room Table 1 / Fig. 3, Playworld Fig. 5-7).

One protocol, read top-down, under every experiment; the rooms, from the ground floor up:

- :mod:`~smile_sb3.experiments.settings`: one dataclass per concern (run, budget, goals, task
  learners, skills, the protocol's settings), the method names and seed keys, and the generator
  of command-line options from a config;
- :mod:`~smile_sb3.experiments.analysis`: exact option models and diffusion times;
- :mod:`~smile_sb3.experiments.runner`: seeds, the process pool, the Ray backend;
- :mod:`~smile_sb3.experiments.protocol`: develop option sets, run goal tasks;
- :mod:`~smile_sb3.experiments.stats` and :mod:`~smile_sb3.experiments.report`: bootstrap
  summaries, markdown and figures;
- the experiments, each composed from them: :mod:`~smile_sb3.experiments.four_room`,
  :mod:`~smile_sb3.experiments.playworld`, :mod:`~smile_sb3.experiments.compare`,
  :mod:`~smile_sb3.experiments.sweep`, :mod:`~smile_sb3.experiments.generalize` (which runs
  compare on generated maps). Each defines ``add_cli(subparsers)``, which registers a
  ``smile-sb3 reproduce <name>`` sub-command, and a config dataclass plus a ``run(config)``
  function for use from Python.
"""
