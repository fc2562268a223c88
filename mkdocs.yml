# The documentation site: `make docs` builds it into runs/site/ (CI builds it with --strict).
site_name: navbench
site_description: Experiment manager and benchmark for deep-RL robot navigation
docs_dir: docs
site_dir: runs/site
strict: true
exclude_docs: |
  hooks.py
hooks:
  - docs/hooks.py
theme:
  name: material
  font: false  # system fonts: the site needs no network (no Google Fonts)
  features:
    - navigation.sections
    - navigation.top
    - search.highlight
    - content.code.copy
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            heading_level: 2
            members_order: source
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    absolute_links: warn
    unrecognized_links: warn
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Tutorial: tutorial.md
  - How-to guides:
      - Train, evaluate, inspect: how-to/train-evaluate.md
      - Resume interrupted work: how-to/resume.md
      - Your own map: how-to/own-map.md
      - Your own world: how-to/own-world.md
      - Your own algorithm: how-to/own-algorithm.md
      - Score an SB3 model or a function: how-to/outside-agents.md
      - Baselines: how-to/baselines.md
      - Sweeps and campaigns: how-to/sweeps.md
      - Export to a robot: how-to/export.md
      - Episode videos: how-to/videos.md
      - Read the report: how-to/report.md
  - Reference:
      - Commands: reference/cli.md
      - Run spec: reference/spec.md
      - Metrics: reference/metrics.md
      - Algorithms and worlds: reference/registries.md
      - File formats: reference/formats.md
      - Python API: reference/api.md
  - Background:
      - The worlds: environment.md
      - The learners and replay noise: algorithms.md
      - Statistics: background/statistics.md
      - Reproducing the paper: background/reproduction.md
      - Speed: background/speed.md
      - Layout of the code: background/layout.md
