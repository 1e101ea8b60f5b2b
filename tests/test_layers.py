"""The layer rules of docs/architecture.md, checked on the source (a cheap import-linter)."""

import ast
import pathlib
import subprocess
import sys

import pytest

PACKAGE = pathlib.Path(__file__).resolve().parents[1] / "mountopt"

# Sub-packages/modules allowed to import each solver library (docs/architecture.md).
ALLOWED = {
    "casadi": ("symbolic", "nlp", "identify"),
    "cvxpy": ("convex",),
    "clarabel": ("convex",),
}


def _imports(path: pathlib.Path) -> set:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


SOURCES = sorted(PACKAGE.rglob("*.py"))


# The numbers-or-symbols shim imports casadi lazily, only when handed a CasADi object.
SHIM = pathlib.Path("model") / "backend.py"


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_solver_imports_stay_in_their_layer(path):
    relative = path.relative_to(PACKAGE)
    layer = relative.parts[0].removesuffix(".py")
    for library, owners in ALLOWED.items():
        if library in _imports(path):
            assert layer in owners or (library == "casadi" and relative == SHIM), (
                f"{relative} imports {library}")


def test_model_imports_nothing_above_it():
    above = {"analysis", "api", "cli", "convex", "coupling", "design", "identify", "io", "nlp",
             "report", "symbolic", "verify"}
    for path in (PACKAGE / "model").rglob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.level >= 2 and node.module:
                assert node.module.split(".")[0] not in above, f"{path.name} imports {node.module}"


def test_import_and_help_load_no_solver_library():
    code = ("import sys, mountopt, mountopt.cli as c\n"
            "try:\n    c.main(['--help'])\nexcept SystemExit:\n    pass\n"
            "print(sorted(m for m in ('casadi', 'cvxpy', 'clarabel') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "[]"
