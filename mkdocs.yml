site_name: auvtrack
site_description: Trajectory-tracking control of underactuated AUVs in Python
repo_name: auvtrack
docs_dir: docs
strict: true
exclude_docs: |
  _hooks/
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - toc.integrate  # the page's contents in the left sidebar: the room of the right one goes to code (extra.css)
extra_css:
  - stylesheets/extra.css
nav:
  - Home: index.md
  - Tutorials:
      - Reproduce the paper: tutorials/reproduce.md
      - Write your own scenario: tutorials/scenario.md
      - Compare controllers fairly: tutorials/compare.md
      - Certify gains: tutorials/certify.md
      - Run a campaign on a Dask cluster: tutorials/campaign.md
      - The REMUS 100 in a current: tutorials/remus.md
      - "Path following: guidance, sensors, EKF": tutorials/guidance.md
      - Export a controller to C: tutorials/export-c.md
      - Co-simulate the controller as an FMU: tutorials/fmu.md
      - Train a policy in the Gymnasium env: tutorials/gym.md
  - Results and guides:
      - "The paper's experiments in depth": results.md
      - "REMUS 100, currents, guidance, sensors": vehicles-and-guidance.md
      - Monte Carlo campaigns: campaigns.md
      - "Using auvtrack: commands, files, limits": usage.md
      - Performance: performance.md
      - Development: development.md
  - Reference:
      - reference/index.md
      - Simulate and results: reference/simulate.md
      - Scenarios: reference/scenarios.md
      - Vehicle model: reference/model.md
      - Controllers: reference/control.md
      - Stability gate and certificates: reference/stability.md
      - Fuzzy inference: reference/fuzzy.md
      - Guidance and disturbances: reference/guidance.md
      - Sensors and navigation: reference/navigation.md
      - Metrics: reference/metrics.md
      - Experiments, comparison, tuning: reference/comparison.md
      - Campaigns: reference/campaign.md
      - Plots, figures and reports: reference/plots.md
      - C export: reference/export.md
      - FMI co-simulation units: reference/fmi.md
      - Gymnasium environment: reference/gym.md
      - Command line: reference/cli.md
      - Errors, I/O, layouts: reference/support.md
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            heading_level: 2
            filters: ["!^_"]
            show_if_no_docstring: false
            merge_init_into_class: true
            # Sphinx roles rendered as cross-references, each object documented once (docs/_hooks/griffe_reference.py)
            extensions:
              - docs/_hooks/griffe_reference.py:SphinxRoles
              - docs/_hooks/griffe_reference.py:DocumentOnce
