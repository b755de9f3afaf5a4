# Contributors: `pip install -e ".[dev]" && pre-commit install` runs these on
# every commit (CI runs the same checks in .ci/run).
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: ruff check --force-exclude
        language: system
        types_or: [python, pyi]
      - id: ruff-format
        name: ruff format
        entry: ruff format --force-exclude
        language: system
        types_or: [python, pyi]
      - id: mypy
        name: mypy
        # The whole package, as CI checks it (an annotation change reaches its callers).
        entry: mypy
        language: system
        pass_filenames: false
        files: ^sloshsim/.*\.py$
