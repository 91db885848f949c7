"""ARCHITECTURE.md names every package of mjinspect, so the map of the code cannot leave one out."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ARCHITECTURE = (ROOT / "ARCHITECTURE.md").read_text(encoding="utf-8")


def _packages() -> list[str]:
    """Every package directory under mjinspect/ (one with an ``__init__.py``), as ``dir/``."""
    package = ROOT / "mjinspect"
    found = {p.parent for p in package.rglob("__init__.py")} - {package}
    return sorted(f"{p.relative_to(package).as_posix()}/" for p in found)


def test_there_are_packages_to_name():
    assert {"introspect/", "cli/", "site/"} <= set(_packages())


def test_architecture_names_every_package():
    missing = [name for name in _packages() if f"`{name}`" not in ARCHITECTURE]
    assert not missing, f"ARCHITECTURE.md does not name {missing}: add a line for each"


def test_architecture_names_the_templates_package():
    # mjinspect.templates is the repository's templates/ (pyproject's package-dir), not a
    # directory under mjinspect/ in a checkout
    assert "`templates/`" in ARCHITECTURE
