"""ruff is configured in pyproject.toml and the tree is clean."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_clean():
    result = subprocess.run(
        [sys.executable, "-m", "ruff", "check", "mjinspect", "tests", "benchmarks"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stdout + result.stderr


def _private_uses(path: Path) -> list[str]:
    """``from mjinspect.x import _name`` and ``module._name`` (module an imported mjinspect
    module) in one file."""
    import ast

    tree = ast.parse(path.read_text(encoding="utf-8"))
    modules: set[str] = set()  # local names bound to mjinspect modules
    found = []

    def private(name: str) -> bool:
        return name.startswith("_") and not name.startswith("__")

    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("mjinspect"):
            for alias in node.names:
                if private(alias.name):
                    found.append(f"{path.name}:{node.lineno} imports {node.module}.{alias.name}")
                # `from mjinspect import bench` binds a module; a class or function is harmless
                modules.add(alias.asname or alias.name)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("mjinspect"):
                    modules.add(alias.asname or alias.name.split(".")[0])
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Attribute)
            and private(node.attr)
            and isinstance(node.value, ast.Name)
            and node.value.id in modules
        ):
            found.append(f"{path.name}:{node.lineno} uses {node.value.id}.{node.attr}")
    return found


def test_no_module_uses_another_modules_private_names():
    files = [p for d in ("mjinspect", "benchmarks") for p in sorted((ROOT / d).rglob("*.py"))]
    found = [use for path in files for use in _private_uses(path)]
    assert not found, "\n".join(found)


def test_tests_use_no_private_names_of_mjinspect():
    files = sorted((ROOT / "tests").rglob("*.py"))
    found = [use for path in files for use in _private_uses(path)]
    assert not found, "\n".join(found)


# --------------------------------------------------------------------------- the architecture

PACKAGE = ROOT / "mjinspect"
# The modules that draw models (pictures, GLB scenes) read MjModel/MjData beside introspect/.
DRAWING = {"render/images.py", "render/glb.py"}


def _modules() -> dict[str, Path]:
    """Every module of the package by dotted name (a package by its own name)."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(ROOT).with_suffix("").parts
        name = ".".join(parts).removesuffix(".__init__")
        out[name] = path
    return out


def _runtime_nodes(tree: ast.AST):
    """Every node of ``tree`` but those under ``if TYPE_CHECKING:`` (annotations only)."""
    todo = [tree]
    while todo:
        node = todo.pop()
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            todo.extend(node.orelse)
            continue
        yield node
        todo.extend(ast.iter_child_nodes(node))


def _import_graph() -> dict[str, set[str]]:
    """Module → the mjinspect modules it imports, anywhere (`mjinspect.digest.imported_modules`:
    the same reading the caches key on)."""
    from mjinspect.digest import imported_modules

    return {name: imported_modules(path, name) for name, path in _modules().items()}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_import_reader_sees_every_kind_of_import(tmp_path):
    from mjinspect.digest import imported_modules

    sample = tmp_path / "sample.py"
    sample.write_text(
        "from typing import TYPE_CHECKING\n"
        "from mjinspect import errors\n"
        "import mjinspect.atomic\n"
        "if TYPE_CHECKING:\n"
        "    from mjinspect.api import layout\n"
        "def f():\n"
        "    from mjinspect.introspect.report import ObsRow\n"
        "    import importlib\n"
        "    return importlib.import_module('mjinspect.cache')\n"
    )
    found = imported_modules(sample, "mjinspect.sample")
    assert found == {
        "mjinspect.errors",
        "mjinspect.atomic",
        "mjinspect.introspect.report",
        "mjinspect.cache",
    }


def test_the_cycle_finder_finds_a_cycle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _cycles(graph) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycle_function_level_imports_included():
    cycles = _cycles(_import_graph())
    assert not cycles, "import cycles:\n" + "\n".join(" <-> ".join(c) for c in cycles)


def _mujoco_uses(path: Path, root: Path = ROOT) -> list[str]:
    """Where ``path`` imports mujoco or names ``MjModel``/``MjData`` in code."""
    out = []
    where = path.relative_to(root)
    for node in _runtime_nodes(ast.parse(path.read_text(encoding="utf-8"))):
        line = getattr(node, "lineno", 0)
        if isinstance(node, ast.Import) and any(
            a.name.split(".")[0] == "mujoco" for a in node.names
        ):
            out.append(f"{where}:{line} imports mujoco")
        elif isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "mujoco":
            out.append(f"{where}:{line} imports from mujoco")
        elif isinstance(node, ast.Name | ast.Attribute):
            ident = node.id if isinstance(node, ast.Name) else node.attr
            if ident in ("MjModel", "MjData"):
                out.append(f"{where}:{line} names {ident}")
    return out


def test_the_mujoco_check_sees_a_use(tmp_path):
    sample = tmp_path / "x.py"
    sample.write_text("import mujoco\n\ndef f(m):\n    return mujoco.MjData(m)\n")
    text = "\n".join(_mujoco_uses(sample, tmp_path))
    assert "imports mujoco" in text and "names MjData" in text
    sample.write_text('"""Reads MjData."""\n')  # prose is not a use
    assert _mujoco_uses(sample, tmp_path) == []


def test_only_introspect_and_the_drawing_modules_touch_mujoco():
    outside = [
        p
        for p in sorted(PACKAGE.rglob("*.py"))
        if p.relative_to(PACKAGE).parts[0] != "introspect"
        and p.relative_to(PACKAGE).as_posix() not in DRAWING
    ]
    found = [use for path in outside for use in _mujoco_uses(path)]
    assert not found, "\n".join(found)


# At most this many modules at the package's root, beside its packages (issue 28).
ROOT_MODULES = 12
MAX_MODULE_LINES = 800  # unless the module is one class or one schema, said in its docstring
MAX_FUNCTION_LINES = 120


def test_the_package_root_holds_at_most_twelve_modules():
    root = sorted(p.name for p in PACKAGE.glob("*.py"))
    assert len(root) <= ROOT_MODULES, root


def test_no_module_is_over_800_lines_unless_it_is_one_class_or_one_schema():
    long = []
    for path in sorted(PACKAGE.rglob("*.py")):
        text = path.read_text(encoding="utf-8")
        lines = text.count("\n")
        doc = ast.get_docstring(ast.parse(text)) or ""
        if lines > MAX_MODULE_LINES and not re.search(r"\bone (class|schema)\b", doc):
            long.append(f"{path.relative_to(ROOT)}: {lines} lines")
    assert not long, "\n".join(long)


def test_no_function_is_over_120_lines():
    long = []
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                n = node.end_lineno - node.lineno + 1
                if n > MAX_FUNCTION_LINES:
                    long.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name}: {n} lines")
    assert not long, "\n".join(long)


def _module_lists(path: Path, root: Path = ROOT) -> list[str]:
    """Literal lists of three or more module names or module files (``"model.py"``,
    ``"mjinspect.x"``, ``"render/glb.py"``): what a hand-kept module list looks like."""
    module = re.compile(r"(mjinspect(\.\w+)+|[\w/]+\.py)")
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.List | ast.Tuple | ast.Set):
            strings = [e.value for e in node.elts if isinstance(e, ast.Constant)]
            names = [s for s in strings if isinstance(s, str) and module.fullmatch(s)]
            if len(names) >= 3:
                out.append(f"{path.relative_to(root)}:{node.lineno} {names[:3]}…")
    return out


def test_the_module_list_check_sees_a_list(tmp_path):
    sample = tmp_path / "x.py"
    sample.write_text('SOURCES = ("catalog.py", "targets.py", "render/glb.py", "data/x.toml")\n')
    assert _module_lists(sample, tmp_path)
    sample.write_text('FORMATS = ("json", "csv", "names")\n')
    assert not _module_lists(sample, tmp_path)


def test_no_module_list_is_kept_by_hand():
    found = [hit for path in sorted(PACKAGE.rglob("*.py")) for hit in _module_lists(path)]
    assert not found, "\n".join(found)


def test_the_wheel_lists_every_package():
    import tomllib

    listed = set(
        tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
    )
    found = {".".join(p.parent.relative_to(ROOT).parts) for p in PACKAGE.rglob("__init__.py")} | {
        "mjinspect.templates"
    }
    assert listed == found
