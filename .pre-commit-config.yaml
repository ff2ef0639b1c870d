# pre-commit hooks: the checks of `make check`, with the tools of the project's venv (no download).
# Set up once: `make setup` (the dev extra brings pre-commit), then `.venv/bin/pre-commit install`.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: .venv/bin/ruff check --force-exclude
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format --check
        entry: .venv/bin/ruff format --check --force-exclude
        language: system
        types: [python]
      - id: mypy
        name: mypy
        entry: .venv/bin/mypy
        language: system
        types: [python]
        pass_filenames: false
      - id: import-linter
        name: import-linter contracts
        entry: .venv/bin/lint-imports
        language: system
        types: [python]
        pass_filenames: false
