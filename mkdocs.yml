# The API reference site: `make docs` builds it into site/ (offline: no fonts or scripts
# fetched), `mkdocs serve` shows it while editing. tests/test_docs_site.py builds it with
# --strict, so a broken link or a missing docstring fails the suite.
site_name: embedrl
site_description: Evolutionary robot learning with pluggable manifold embeddings
# repo_url: where the repository is published; links to its files (conf/, results/) then
# point there (docs/hooks.py), and are written as paths without it
docs_dir: docs
site_dir: site
strict: true
validation:
  omitted_files: info
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

theme:
  name: material
  font: false            # the system's fonts: nothing fetched from Google
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight

hooks:
  - docs/hooks.py

plugins:
  - search
  # the tutorials (docs/tutorials/*.py, jupytext's percent format), executed by the build so
  # that their figures are made from the code beside them (none is committed);
  # EMBEDRL_DOCS_EXECUTE=false renders them without outputs (the suite's build: the suite runs
  # them itself, tests/test_tutorials.py)
  - mkdocs-jupyter:
      include: ["tutorials/*.py"]
      execute: !ENV [EMBEDRL_DOCS_EXECUTE, true]
      allow_errors: false
      kernel_name: python3
      include_source: true   # the .py beside the page, to download
      cache: false           # a cached page would show the outputs of older code
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            members_order: source
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
            filters: ["!^_"]

nav:
  - Home: index.md
  - Tutorials:
      - Your first robot: tutorials/first_robot.py
      - Your own embedding: tutorials/your_own_embedding.py
      - A sweep and its report: tutorials/sweep_and_report.py
  - API reference:
      - api/index.md
      - Embeddings: api/embeddings.md
      - Simulator and torchrl: api/simulator.md
      - Evolution: api/evolution.md
      - Gymnasium and SB3: api/gym.md
      - Reports: api/report.md
  - Guides:
      - Run folders: run_folders.md
      - Reproducibility: reproducibility.md
      - Reports: reports.md
      - Cluster: cluster.md
      - Embedding plugins: plugins.md
      - Gymnasium: gym.md
      - Reliability: reliability.md
      - Performance: performance.md
  - Findings:
      - The paper reproduced: paper/report.md
      - The paper's findings: paper/findings.md
      - Open questions: future/README.md
      - Embeddings: embeddings/README.md
      - Optimizers: optimizers/README.md
      - Sonar faults: robustness/README.md
      - Generalization: generalization/README.md
      - More redundancy: scale/README.md
      - Tuning: tune/README.md
      - PPO beside CMA-ES: rl/README.md
