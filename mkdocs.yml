site_name: coadapt-study
site_description: Run, simulate and analyse a human-robot co-adaptation study for contact-rich tasks.
docs_dir: docs
strict: true
exclude_docs: |
  probes/
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
hooks:
  - coadapt_study/docsite/hooks.py  # the protocol, data, CLI and device references and the API pages, from the code
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            extensions:
              - coadapt_study/docsite/griffe_roles.py:SphinxRolesAsCode
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            members_order: source
            heading_level: 3
markdown_extensions:
  - attr_list
  - admonition
  - tables
  - toc:
      permalink: true
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Running a study with participants:
      - Overview: running-a-study.md
      - A session with a real participant: real-session.md
      - Online, in the participant's browser: online.md
  - Simulating a study and its ablations:
      - Overview: simulating.md
      - The paper's regime: regime.md
      - Comparing arms: comparisons.md
      - Ablations: ablations.md
      - Sweep maps: sweeps.md
      - Power: power.md
  - Analysing data: analysing.md
  - Exporting to Minari: export.md
  - Reference:
      - Protocol: reference/protocol.md
      - Data: reference/data.md
      - Command line: reference/cli.md
      - Devices: reference/devices.md
  - Benchmarks: benchmarks.md
  - Architecture: architecture.md
  - API reference: api/index.md  # expanded into one page per package by the hook
