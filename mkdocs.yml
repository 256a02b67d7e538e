site_name: springskin
site_description: Reactive whole-body obstacle avoidance for mobile manipulators from distributed proximity sensing
docs_dir: docs
strict: true
theme:
  name: readthedocs
  navigation_depth: 3
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Your robot: your-robot.md
  - Robot files: robots.md
  - "The memory and whole-body springs": memory.md
  - Scenario files: scenarios.md
  - The method: method.md
  - The case studies: case-studies.md
  - "Sensor models: time-of-flight": sensor-models.md
  - "Sensor timing: clocks, bus, bias": sensor-timing.md
  - Beyond the thesis: beyond-the-thesis.md
  - SkinBench: skinbench.md
  - Speed: speed.md
  - The run folder and report: run-folder.md
  - ROS 2: ros2.md
  - Safety distances: safety.md
  - "Reliability: sensor faults": reliability.md
  - "Long runs: the soak": soak.md
  - The command line: cli.md
  - Architecture: architecture.md
  - Testing: testing.md
  - API reference: api.md
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
extra_javascript:
  - javascripts/mathjax.js
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            extensions:
              - tools/griffe_rst.py:RstRoles
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            members_order: source
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            filters: ["!^_"]
