"""The package's layers, bottom to top: a module imports only from its own layer or lower ones, the
learning layer runs without Drake, and no module or function outgrows one sitting."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "eqv_planner"

# Bottom to top; a module may import from its own layer and the ones before it.
LAYERS = (
    ("types", "validation", "jsonio", "locking", "assets", "plots", "config"),
    ("sim",),
    ("perception",),
    ("learning",),
    ("decide",),
    ("data",),
    ("evaluation", "training"),
    ("viz",),
    ("apps",),
)
RANK = {name: i for i, names in enumerate(LAYERS) for name in names}
MAX_MODULE_LINES = 500
MAX_FUNCTION_LINES = 80


def _modules():
    return sorted(p for p in PACKAGE.rglob("*.py"))


def _top(path: Path) -> str:
    rel = path.relative_to(PACKAGE)
    return rel.parts[0].removesuffix(".py")


def _imported_tops(path: Path) -> set[str]:
    """The eqv_planner top-level names `path` imports, relative imports resolved, at any depth."""
    tree = ast.parse(path.read_text())
    package = list(path.relative_to(PACKAGE.parent).parts[:-1])
    tops = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - (node.level - 1)]
                names = [".".join(base + ([node.module] if node.module else []))]
            else:
                names = [node.module or ""]
            if names == ["eqv_planner"]:
                names = [f"eqv_planner.{a.name}" for a in node.names]
        else:
            continue
        for name in names:
            parts = name.split(".")
            if parts[0] == "eqv_planner" and len(parts) > 1:
                tops.add(parts[1])
    return tops


def test_every_module_belongs_to_a_layer():
    assert {_top(p) for p in _modules() if p.name != "__init__.py" or p.parent != PACKAGE} <= set(RANK)


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_import_from_a_higher_layer(path):
    if path.parent == PACKAGE and path.name == "__init__.py":
        return
    own = RANK[_top(path)]
    higher = {t for t in _imported_tops(path) if RANK[t] > own}
    assert not higher, f"{path.relative_to(PACKAGE)} (layer {_top(path)}) imports from {sorted(higher)}"


def test_learning_and_the_domain_types_import_no_drake():
    code = ("import sys; import eqv_planner.types, eqv_planner.learning.checkpoint, eqv_planner.learning.part_kind, "
            "eqv_planner.learning.equivariance, eqv_planner.learning.published; "
            "print(sorted({m.split('.')[0] for m in sys.modules if m.startswith('pydrake')}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_the_simulation_does_not_import_the_viewer():
    for path in (PACKAGE / "sim").rglob("*.py"):
        assert "viz" not in _imported_tops(path), path


def test_data_takes_no_labels_from_learning():
    for path in (PACKAGE / "data").rglob("*.py"):
        tree = ast.parse(path.read_text())
        names = {a.name for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module
                 and n.module.startswith("eqv_planner.learning") for a in n.names}
        assert "handle_points" not in names, path


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_modules_and_functions_fit_one_sitting(path):
    text = path.read_text()
    assert len(text.splitlines()) <= MAX_MODULE_LINES, f"{path.name}: {len(text.splitlines())} lines"
    long = [(n.name, n.end_lineno - n.lineno + 1) for n in ast.walk(ast.parse(text))
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)) and n.end_lineno - n.lineno + 1 > MAX_FUNCTION_LINES]
    assert not long, f"{path.relative_to(PACKAGE)}: functions over {MAX_FUNCTION_LINES} lines: {long}"
