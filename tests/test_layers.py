"""The layer rules of docs/architecture.md, checked on the source (a small import-linter).

Every ``import`` and ``from … import`` of every module under ``mountopt/`` — at module level,
inside functions, under ``if``/``try`` — is parsed with :mod:`ast`, relative imports are resolved
against the module's package, and the target's layer must be the importer's own or one below
it in the order documented in ``docs/architecture.md`` (the order is read from that file, so
the doc and the check cannot drift apart). The checker is itself tested on planted violations.
"""

from __future__ import annotations

import ast
import pathlib
import re
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "mountopt"
ARCHITECTURE = ROOT / "docs" / "architecture.md"

# Sub-packages allowed to import each solver library (docs/architecture.md, "Rules").
ALLOWED = {
    "casadi": ("symbolic", "nlp", "identify"),
    "cvxpy": ("convex",),
    "clarabel": ("convex",),
}
# The numbers-or-symbols shim imports casadi lazily, only when handed a CasADi object.
SHIM = "mountopt.model.backend"


# --- the documented order ---------------------------------------------------------------------

def documented_layers(text: str) -> list:
    """The layers of the architecture tree, top first: a list of sets of unit names.

    A unit is a sub-package (``nlp/``), a top-level module (``api.py`` → ``api``) or the package
    facade (``__init__.py`` → ``__init__``). One line of the tree is one layer; a line may name
    several units separated by commas (``api.py, solve_api.py``).
    """
    match = re.search(r"^```\n(.*?)^```", text, re.S | re.M)
    if match is None:
        raise ValueError("docs/architecture.md has no layer tree (a ``` block)")
    layers = []
    for line in match.group(1).splitlines():
        head = re.match(r"^((?:[\w.]+/?)(?:,\s*[\w.]+/?)*)(?:\s{2,}|$)", line)
        if not head:
            continue
        units = {name.strip().removesuffix("/").removesuffix(".py")
                 for name in head.group(1).split(",")}
        layers.append(units)
    return layers


def layer_index(layers: list) -> dict:
    """Unit name → its position in the order (0 = top)."""
    index = {}
    for i, units in enumerate(layers):
        for unit in units:
            if unit in index:
                raise ValueError(f"{unit!r} appears twice in the layer tree")
            index[unit] = i
    return index


# --- the imports of the source ----------------------------------------------------------------

def module_name(path: pathlib.Path, package: pathlib.Path) -> str:
    """``mountopt/nlp/builder.py`` → ``mountopt.nlp.builder`` (``__init__`` → the package)."""
    parts = list(path.relative_to(package.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_module(name: str, package: pathlib.Path) -> bool:
    relative = pathlib.Path(*name.split(".")[1:]) if "." in name else pathlib.Path()
    base = package / relative
    return base.with_suffix(".py").is_file() or (base / "__init__.py").is_file()


def imports_of(source: str, module: str, is_package: bool, package: pathlib.Path) -> list:
    """Every ``(line, imported module)`` of a module's source, relative imports resolved.

    ``from X import name`` imports ``X.name`` when that is a module of the package (e.g.
    ``from . import backend``), else ``X`` (``name`` is an attribute of ``X``).
    """
    here = module.split(".") if is_package else module.split(".")[:-1]
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                if node.level > len(here):
                    raise ValueError(f"{module}:{node.lineno}: relative import beyond the top")
                base = here[:len(here) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            for alias in node.names:
                child = f"{target}.{alias.name}"
                if target.split(".")[0] == package.name and _is_module(child, package):
                    found.append((node.lineno, child))
                else:
                    found.append((node.lineno, target))
    return sorted(set(found))


def unit_of(module: str) -> str:
    """``mountopt.nlp.builder`` → ``nlp``; ``mountopt.api`` → ``api``; ``mountopt`` → ``__init__``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def layer_violations(package: pathlib.Path, layers: list) -> list:
    """Every import, anywhere in the package, of a layer above the importer's; and every unit
    of the package missing from the documented order."""
    index = layer_index(layers)
    problems = []
    for path in sorted(package.rglob("*.py")):
        module = module_name(path, package)
        unit = unit_of(module)
        if unit not in index:
            problems.append(f"{path.relative_to(package.parent)}: unit {unit!r} is not in the "
                            "layer tree of docs/architecture.md")
            continue
        source = path.read_text(encoding="utf-8")
        for line, target in imports_of(source, module, path.name == "__init__.py", package):
            if target.split(".")[0] != package.name:
                continue
            other = unit_of(target)
            if other not in index:
                problems.append(f"{module}:{line} imports {target}, which is in no layer")
            elif index[other] < index[unit]:
                problems.append(f"{module}:{line} imports {target}: layer {other!r} is above "
                                f"{unit!r}")
    return problems


def solver_violations(package: pathlib.Path) -> list:
    """Imports of casadi / cvxpy / clarabel outside the sub-packages allowed to use them."""
    problems = []
    for path in sorted(package.rglob("*.py")):
        module = module_name(path, package)
        unit = unit_of(module)
        for line, target in imports_of(path.read_text(encoding="utf-8"), module,
                                       path.name == "__init__.py", package):
            library = target.split(".")[0]
            if library in ALLOWED and unit not in ALLOWED[library] and not (
                    library == "casadi" and module == SHIM):
                problems.append(f"{module}:{line} imports {library}")
    return problems


LAYERS = documented_layers(ARCHITECTURE.read_text(encoding="utf-8"))


# --- the rules on mountopt --------------------------------------------------------------------

def test_the_documented_tree_is_the_package():
    """Every sub-package and top-level module is in the tree, and nothing else is."""
    units = {unit_of(module_name(p, PACKAGE)) for p in PACKAGE.rglob("*.py")}
    documented = set().union(*LAYERS)
    assert units == documented, (sorted(units - documented), sorted(documented - units))


def test_every_import_respects_the_documented_order():
    assert layer_violations(PACKAGE, LAYERS) == []


def test_solver_imports_stay_in_their_layer():
    assert solver_violations(PACKAGE) == []


def test_the_order_is_the_documented_one():
    """Spot checks of the order the issue is about: the entry point is in the analysis layer,
    the version is a leaf, and the verifier sits below the optimisers it checks."""
    index = layer_index(LAYERS)
    assert index["cli"] < index["api"] < index["nlp"] < index["convex"] < index["verify"]
    assert index["identify"] < index["nlp"] < index["symbolic"] < index["model"]
    assert index["verify"] < index["analysis"] < index["model"] < index["_version"]
    assert index["__init__"] < index["api"]


def test_import_and_help_load_no_solver_library():
    code = ("import sys, mountopt, mountopt.cli as c\n"
            "try:\n    c.main(['--help'])\nexcept SystemExit:\n    pass\n"
            "print(sorted(m for m in ('casadi', 'cvxpy', 'clarabel') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "[]"


# --- the checker on planted violations --------------------------------------------------------

_TREE = """\
```
top/            the top layer
mid.py, side.py  two modules of one layer
low/            the lowest package
_leaf.py        a leaf
```
"""


def _plant(tmp_path, files: dict) -> pathlib.Path:
    package = tmp_path / "pkg"
    for name, source in {"__init__.py": "", "top/__init__.py": "", "low/__init__.py": "",
                         "mid.py": "", "side.py": "", "_leaf.py": "", **files}.items():
        path = package / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(source, encoding="utf-8")
    return package


def test_the_tree_parser_reads_units_and_shared_lines():
    assert documented_layers(_TREE) == [{"top"}, {"mid", "side"}, {"low"}, {"_leaf"}]


def test_a_clean_synthetic_tree_passes(tmp_path):
    layers = [{"__init__"}] + documented_layers(_TREE)
    package = _plant(tmp_path, {
        "top/a.py": "from ..mid import x\nfrom .. import side\nimport pkg.low.b\n",
        "mid.py": "from .side import y\nfrom ._leaf import v\n",
        "low/b.py": "from . import c\nfrom .._leaf import v\n",
        "low/c.py": "",
        "__init__.py": "from .top import a\n",
    })
    assert layer_violations(package, layers) == []


@pytest.mark.parametrize("name, source, expected", [
    ("low/b.py", "from ..mid import x\n", "pkg.low.b:1 imports pkg.mid: layer 'mid' is above 'low'"),
    ("low/b.py", "def f():\n    from ..top import a\n",
     "pkg.low.b:2 imports pkg.top: layer 'top' is above 'low'"),
    ("low/b.py", "try:\n    import pkg.top.a\nexcept ImportError:\n    pass\n",
     "pkg.low.b:2 imports pkg.top.a: layer 'top' is above 'low'"),
    ("_leaf.py", "from . import low\n", "pkg._leaf:1 imports pkg.low: layer 'low' is above '_leaf'"),
    ("low/__init__.py", "from .. import __version__\n",
     "pkg.low:1 imports pkg: layer '__init__' is above 'low'"),
    ("mid.py", "class A:\n    def m(self):\n        from pkg import top\n",
     "pkg.mid:3 imports pkg.top: layer 'top' is above 'mid'"),
])
def test_a_planted_violation_is_found(tmp_path, name, source, expected):
    layers = [{"__init__"}] + documented_layers(_TREE)
    package = _plant(tmp_path, {name: source})
    assert layer_violations(package, layers) == [expected]


def test_an_undocumented_unit_and_a_misplaced_solver_import_are_found(tmp_path):
    layers = [{"__init__"}] + documented_layers(_TREE)
    package = _plant(tmp_path, {"extra.py": "", "mid.py": "import casadi\n"})
    assert layer_violations(package, layers) == [
        "pkg/extra.py: unit 'extra' is not in the layer tree of docs/architecture.md"]
    assert solver_violations(package) == ["pkg.mid:1 imports casadi"]


def test_the_real_checker_would_catch_the_old_cycle():
    """``from .. import __version__`` inside a function of verify/ (the issue's cycle)."""
    source = "def f():\n    from .. import __version__\n"
    found = imports_of(source, "mountopt.verify.verifier", False, PACKAGE)
    assert found == [(2, "mountopt")]
    index = layer_index(LAYERS)
    assert index[unit_of("mountopt")] < index["verify"]
