"""What docs/architecture.md claims of the package's layout, checked on its source.

* no import circle at run time (every import not under ``if TYPE_CHECKING:``, those
  inside functions included: a late import is still a circle when it runs), but for
  the one upward call the design has: a result's ``plot`` delegate imports
  ``sloshsim.figures`` when called (as python-control's ``LTI.bode_plot`` imports its
  plotting module), and figures draws what the engines and the theory computed;
* no module over MAX_LINES lines;
* matplotlib imported at run time only under ``sloshsim/figures/`` (the result
  objects' ``plot`` methods delegate there);
* model classes tested by ``isinstance`` only where a model states its own equations
  (the System implementations) or where an engine builds a model's MuJoCo side;
* every module says what it is for.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "sloshsim"
MAX_LINES = 800
#: Modules that may test a model's class: the models themselves, and the MuJoCo engine's builders.
MODEL_TYPE_TESTS = {
    "sloshsim.model",
    "sloshsim.pendulum",
    "sloshsim.system",
    "sloshsim.analog",
    "sloshsim.analog._spec",
    "sloshsim.analog._pendulum",
}
MODEL_CLASSES = {"BauerModel", "LiquidModel", "PendulumModel"}


def _modules() -> dict[str, Path]:
    out = {}
    for f in sorted(PACKAGE.rglob("*.py")):
        parts = list(f.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = f
    return out


MODULES = _modules()


def _is_type_checking(node: ast.If) -> bool:
    return "TYPE_CHECKING" in ast.unparse(node.test)


def _runtime_imports(tree: ast.Module, *, late: bool = True) -> list[ast.Import | ast.ImportFrom]:
    """Every import statement that runs, at module level or (``late``) inside a function,
    but not under TYPE_CHECKING."""
    found: list[ast.Import | ast.ImportFrom] = []

    def visit(node: ast.AST) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and _is_type_checking(child):
                for other in child.orelse:
                    visit_one(other)
                continue
            if not late and isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
                continue
            visit_one(child)

    def visit_one(node: ast.AST) -> None:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            found.append(node)
        else:
            visit(node)

    visit(tree)
    return found


def _is_figures(name: str) -> bool:
    return name == "sloshsim.figures" or name.startswith("sloshsim.figures.")


def _targets(name: str, path: Path, node: ast.Import | ast.ImportFrom) -> set[str]:
    """The sloshsim modules an import statement loads."""
    if isinstance(node, ast.Import):
        return {a.name for a in node.names if a.name in MODULES}
    if node.level:
        package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
        base = package[: len(package) - node.level + 1]
        target = ".".join(base + ([node.module] if node.module else []))
    else:
        target = node.module or ""
    out = set()
    for alias in node.names:
        sub = f"{target}.{alias.name}"
        if sub in MODULES:
            out.add(sub)
        elif target in MODULES:
            out.add(target)
    return out


def _graph() -> dict[str, set[str]]:
    graph = {}
    for name, path in MODULES.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        edges: set[str] = set()
        for node in _runtime_imports(tree):
            edges |= _targets(name, path, node)
        if not _is_figures(name):
            # the plot delegates' late imports of figures: the one upward call
            top: set[str] = set()
            for node in _runtime_imports(tree, late=False):
                top |= _targets(name, path, node)
            edges -= {m for m in edges - top if _is_figures(m)}
        graph[name] = edges - {name}
    return graph


def _circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def strong(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in graph:
        if v not in index:
            strong(v)
    return out


def test_the_circle_finder_finds_a_late_circle():
    # a imports b at module level, b imports a inside a function: a circle when it runs.
    a = ast.parse("from . import b\n")
    b = ast.parse("def f():\n    from . import a\n")
    graph = {
        "sloshsim.a": {"sloshsim.b"} if _runtime_imports(a) else set(),
        "sloshsim.b": {"sloshsim.a"} if _runtime_imports(b) else set(),
    }
    assert _circles(graph) == [["sloshsim.a", "sloshsim.b"]]
    hidden = ast.parse("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from . import a\n")
    assert [n for n in _runtime_imports(hidden) if isinstance(n, ast.ImportFrom) and n.level] == []


def test_no_import_circle_at_run_time():
    assert _circles(_graph()) == []


@pytest.mark.parametrize("name", sorted(MODULES))
def test_no_module_is_over_the_line_limit(name):
    lines = MODULES[name].read_text(encoding="utf-8").count("\n")
    assert lines <= MAX_LINES, f"{name} has {lines} lines (limit {MAX_LINES}): split it by concern"


def test_only_the_plot_delegates_reach_up_to_figures():
    # outside figures/, nothing imports it at module level (a delegate imports it when called)
    offenders = []
    for name, path in MODULES.items():
        if _is_figures(name) or name in ("sloshsim", "sloshsim.cli") or name.startswith("sloshsim.cli."):
            continue
        for node in _runtime_imports(ast.parse(path.read_text(encoding="utf-8")), late=False):
            if any(_is_figures(m) for m in _targets(name, path, node)):
                offenders.append(f"{name}:{node.lineno}")
    assert offenders == []


def test_matplotlib_only_under_figures():
    offenders = []
    for name, path in MODULES.items():
        if _is_figures(name):
            continue
        for node in _runtime_imports(ast.parse(path.read_text(encoding="utf-8"))):
            mods = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
            if any(m == "matplotlib" or m.startswith("matplotlib.") for m in mods):
                offenders.append(f"{name}:{node.lineno}")
    assert offenders == [], f"matplotlib imported outside sloshsim/figures/: {offenders}"


def test_model_classes_are_tested_only_by_the_models_and_the_engine_builders():
    offenders = []
    for name, path in MODULES.items():
        if name in MODEL_TYPE_TESTS:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "isinstance" and len(node.args) == 2:
                names = {n.id for n in ast.walk(node.args[1]) if isinstance(n, ast.Name)}
                if names & MODEL_CLASSES:
                    offenders.append(f"{name}:{node.lineno}")
            if (
                isinstance(node, ast.Call)
                and getattr(node.func, "id", None) == "getattr"
                and len(node.args) >= 2
                and isinstance(node.args[1], ast.Constant)
                and node.args[1].value == "kind"
            ):
                offenders.append(f"{name}:{node.lineno} (getattr kind)")
    assert offenders == [], f"model kinds tested outside the System implementations and the builders: {offenders}"


@pytest.mark.parametrize("name", sorted(MODULES))
def test_every_module_says_what_it_is_for(name):
    tree = ast.parse(MODULES[name].read_text(encoding="utf-8"))
    assert ast.get_docstring(tree), f"{name} has no module docstring"
