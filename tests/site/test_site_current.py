"""The pages committed under site/ are what `mjinspect site build` writes from this code."""

from __future__ import annotations

import re
from pathlib import Path

from mjinspect import site
from mjinspect.introspect.versions import versions

ROOT = Path(__file__).resolve().parents[2]


def _pins() -> dict[str, str]:
    text = (ROOT / "constraints.txt").read_text()
    return dict(re.findall(r"^([A-Za-z0-9_.-]+)==(\S+)", text, flags=re.M))


def test_constraints_pin_the_versions_the_site_was_built_with():
    built = site.check_site(out="site", results="results", sweeps=None, pictures=False).built_with
    assert built is not None, "site/manifest.json names no versions: run `mjinspect site build`"
    # the libraries the site's numbers depend on; the other pins are the ecosystem's packages
    pins = {lib: version for lib, version in _pins().items() if lib in built}
    assert set(pins) == {"mujoco", "gymnasium", "numpy"}
    assert {lib: built[lib] for lib in pins} == pins


def test_committed_site_is_current(monkeypatch):
    monkeypatch.chdir(ROOT)  # pages name the results directory as it was given: "results"
    result = site.check_site(out="site", results="results")
    assert not result.version_changes, (
        f"site/ was built with other versions {result.version_changes} (built, installed): "
        "install with `-c constraints.txt`, as .ci/run does"
    )
    assert result.installed == versions()
    assert result.ok, (
        f"site/ is stale (stale {result.stale}, missing {result.missing}, extra {result.extra}); "
        "run `mjinspect site build` and commit site/"
    )
