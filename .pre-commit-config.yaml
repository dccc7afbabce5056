# `pip install pre-commit && pre-commit install`: the checks CI's reviewers expect, before every commit.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: ruff check --fix
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format
        entry: ruff format
        language: system
        types: [python]
      - id: import-linter
        name: import-linter (the package's layering)
        entry: lint-imports
        language: system
        pass_filenames: false
        types: [python]
