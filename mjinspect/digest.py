"""One canonical JSON text and one hash, for every key mjinspect derives from data.

Run-record keys (``results/<env>/<algo>/<key>.json``), the site's cache keys and the names of its
generated assets all come from here, so equal inputs give equal keys everywhere.
"""

from __future__ import annotations

import ast
import hashlib
import json
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from mjinspect.introspect.report import to_jsonable


def canonical_json(value: Any) -> str:
    """Compact JSON with sorted keys of ``value`` (dataclasses, numpy values and all).

    NaN becomes null and infinities the strings ``"inf"``/``"-inf"``
    (`mjinspect.report.to_jsonable`), so the text is valid JSON and the same value always gives the
    same text.
    """
    return json.dumps(to_jsonable(value), sort_keys=True, separators=(",", ":"), allow_nan=False)


def sha256_hex(data: bytes | str) -> str:
    """The SHA-256 hex digest of ``data`` (a string is hashed as UTF-8)."""
    raw = data.encode() if isinstance(data, str) else data
    return hashlib.sha256(raw).hexdigest()


def digest(value: Any) -> str:
    """The SHA-256 hex digest of ``canonical_json(value)``."""
    return sha256_hex(canonical_json(value))


# --------------------------------------------------------------------------- source


def _package_root() -> Path:
    return Path(__file__).resolve().parent


def _module_file(name: str) -> Path | None:
    """The file of mjinspect module ``name`` (dotted), or None when it is not one."""
    parts = name.split(".")
    if parts[0] != "mjinspect":
        return None
    base = _package_root().joinpath(*parts[1:])
    for path in (base / "__init__.py", base.with_suffix(".py")):
        if path.is_file():
            return path
    return None


def imported_modules(path: Path, name: str) -> set[str]:
    """The mjinspect modules the file ``path`` (module ``name``) imports, anywhere in it
    (inside functions too, and ``importlib.import_module("mjinspect.…")``) but under ``if
    TYPE_CHECKING:`` (annotations only). ``from package import name`` counts as the submodule
    when ``name`` is one, else as the package."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    todo: list[ast.AST] = [ast.parse(path.read_text(encoding="utf-8"))]
    while todo:
        node = todo.pop()
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            todo.extend(node.orelse)
            continue
        todo.extend(ast.iter_child_nodes(node))
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*up, base] if base else up)
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                found.add(sub if _module_file(sub) is not None else base)
        elif (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute)
            and node.func.attr == "import_module"
            and node.args
            and isinstance(node.args[0], ast.Constant)
        ):
            found.add(str(node.args[0].value))
    return {n for n in found if n != name and _module_file(n) is not None}


def source_closure(roots: Iterable[str], within: str = "mjinspect") -> dict[str, Path]:
    """The modules ``roots`` (dotted mjinspect names: a package stands for every module in it)
    and, transitively, every module under ``within`` (a dotted prefix) that they import, by name
    and file.

    Read from the source (imports inside functions too), so no list of modules is kept by hand:
    the caches key on what the code really imports.
    """
    todo: list[str] = []
    for root in roots:
        path = _module_file(root)
        if path is None:
            raise ValueError(f"{root} is not an mjinspect module")
        todo.append(root)
        if path.name == "__init__.py":
            for sub in sorted(path.parent.rglob("*.py")):
                rel = sub.relative_to(_package_root()).with_suffix("").parts
                todo.append(".".join(("mjinspect", *rel)).removesuffix(".__init__"))
    starts = set(todo)
    out: dict[str, Path] = {}
    while todo:
        name = todo.pop()
        path = _module_file(name)
        inside = name == within or name.startswith(within + ".") or name in starts
        if name in out or path is None or not inside:
            continue
        out[name] = path
        todo.extend(imported_modules(path, name))
    return out


def source_digest(roots: Iterable[str], within: str = "mjinspect") -> str:
    """Hash of the source of `source_closure`'s modules (their paths and bytes)."""
    h = hashlib.sha256()
    root = _package_root()
    for _, path in sorted(source_closure(roots, within).items()):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()
