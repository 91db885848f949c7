"""The introspection layer never imports the render layer: ``mjinspect.introspect.observation`` and all its
modules load without ``mjinspect.render``, and no module of it names ``mjinspect.render`` or
another module's ``_private`` name. (``render.explain`` may read the field catalogue; not back.)"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import mjinspect.introspect.observation

PACKAGE = Path(mjinspect.introspect.observation.__file__).resolve().parent
MODULES = sorted(PACKAGE.glob("*.py"))

_IMPORT_ALL = """
import pkgutil, sys
import mjinspect.introspect.observation as package
for info in pkgutil.iter_modules(package.__path__, package.__name__ + "."):
    __import__(info.name)
print("\\n".join(sorted(name for name in sys.modules if name.startswith("mjinspect"))))
"""


def test_the_package_has_the_modules_it_documents():
    assert [p.name for p in MODULES] == [
        "__init__.py",
        "derived.py",
        "fields.py",
        "fit.py",
        "liveness.py",
        "probe.py",
        "rivals.py",
        "screen.py",
        "sources.py",
        "steppath.py",
        "units.py",
        "verify.py",
    ]


def test_importing_every_module_loads_no_renderer():
    loaded = subprocess.run(
        [sys.executable, "-c", _IMPORT_ALL], check=True, capture_output=True, text=True
    ).stdout.split()
    assert {"mjinspect.introspect.observation.fields", "mjinspect.introspect.observation.verify"} <= set(loaded)
    assert [name for name in loaded if name.startswith("mjinspect.render")] == []


def _imports(path: Path) -> list[tuple[str, str]]:
    """(module, name) of every import in ``path``, inside functions too (lazy imports count)."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [(alias.name, "") for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module:
            out += [(node.module, alias.name) for alias in node.names]
    return out


def test_no_module_names_the_render_layer_or_a_private_name():
    explain = PACKAGE.parents[1] / "render" / "explain.py"
    for path in MODULES:
        for module, _ in _imports(path):
            assert not module.startswith("mjinspect.render"), f"{path.name} imports {module}"
    for path in [*MODULES, explain]:
        for module, name in _imports(path):
            if module.startswith("mjinspect"):
                assert not name.startswith("_"), f"{path.name}: from {module} import {name}"
