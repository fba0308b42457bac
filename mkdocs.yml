# The docs site: `pip install -e ".[docs]"`, then `mkdocs build --strict` (site/) or
# `mkdocs serve`. The numbers in the pages come from benchmarks/results/ through
# scripts/render_docs.py; a stale one fails the strict build (scripts/mkdocs_hooks.py).
site_name: smile-sb3
site_description: >-
  SMILe (Self-Motivated Incremental Learning) skill discovery for Gymnasium and
  Stable-Baselines3
strict: true

theme:
  name: material
  font: false # the system fonts: nothing fetched from Google when the pages are read
  features:
    - navigation.sections
    - navigation.footer
    - content.code.copy
    - toc.follow

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.superfences

hooks:
  - scripts/mkdocs_hooks.py

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          options:
            docstring_style: google
            extensions:
              - scripts/mkdocs_griffe.py:PackageDirs
              - scripts/mkdocs_griffe.py:DocstringDialect
            filters: ["!^_"]
            members_order: source
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            show_symbol_type_heading: true
            show_symbol_type_toc: true

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Guide:
      - Bring your own env: environments.md
      - Options and wrappers: options.md
      - Development and subgoal rules: development.md
      - Task learners: task-learners.md
      - Stable-Baselines3: sb3.md
      - The compiled engine: engine.md
      - Command line: cli.md
  - Results:
      - Reproduction results: results.md
      - How the numbers are made: numbers.md
  - API reference:
      - Overview: api/index.md
      - smile_sb3: api/smile_sb3.md
      - smile_sb3.smile: api/smile.md
      - smile_sb3.options: api/options.md
      - smile_sb3.wrappers: api/wrappers.md
      - smile_sb3.wrappers.minigrid: api/minigrid.md
      - smile_sb3.tabular: api/tabular.md
      - smile_sb3.spaces and model: api/spaces.md
      - smile_sb3.interest: api/interest.md
      - smile_sb3.discovery: api/discovery.md
      - smile_sb3.skills: api/skills.md
      - smile_sb3.engine: api/engine.md
      - smile_sb3.smdp_dqn: api/smdp_dqn.md
      - smile_sb3.smdp_ppo: api/smdp_ppo.md
      - smile_sb3.envs: api/envs.md
      - smile_sb3.callbacks: api/callbacks.md
      - smile_sb3.plotting: api/plotting.md
