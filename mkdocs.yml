# The documentation site: `pip install -e '.[docs]' && mkdocs build --strict` (tests/test_docs_site.py runs it).
# Pages outside docs/ (the README as the home page, the studies' folders, the speed artifacts) are added by
# docs/hooks/repo_pages.py, which also resolves links the way GitHub does.
site_name: dexspec
site_description: Dexterous-manipulation RL experiments as validated YAML specs
docs_dir: docs
site_dir: site
exclude_docs: |
  hooks/
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
hooks:
  - docs/hooks/repo_pages.py
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: null
            show_root_heading: true
            show_root_full_path: true
            show_source: false
            show_signature_annotations: true
            separate_signature: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Specs: spec_format.md
  - Your own task: your_own_task.md
  - Plugins: plugins.md
  - Run folders: runs.md
  - Experiment tracking: tracking.md
  - Ablations and sweeps: ablations.md
  - Results: results.md
  - The D'Claw profile: dclaw.md
  - Hardware: hardware.md
  - Speed: speed.md
  - GPU engine: gpu_engine.md
  - Gymnasium: gymnasium.md
  - Python API: api.md
