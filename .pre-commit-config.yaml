# The checks of `make lint`, before each commit: `.venv/bin/pre-commit install` once (pre-commit is not a project
# dependency; `pipx install pre-commit` or the venv's pip). The hooks run the project's own locked tools from .venv/.
repos:
  - repo: local
    hooks:
      - id: ruff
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
        name: mypy (the whole package, as make lint runs it)
        entry: .venv/bin/mypy
        language: system
        pass_filenames: false
        files: ^src/bonepose/
      - id: lint-imports
        name: the layers of src/bonepose (import-linter)
        entry: .venv/bin/lint-imports --no-cache
        language: system
        pass_filenames: false
        files: ^src/bonepose/
