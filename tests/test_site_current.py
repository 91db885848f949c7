"""The site pages committed under site/ are what `mjinspect site build` writes from this code."""

from __future__ import annotations

from pathlib import Path

from mjinspect import site

ROOT = Path(__file__).resolve().parents[1]


def test_committed_site_is_current(monkeypatch):
    monkeypatch.chdir(ROOT)  # pages name the results directory as it was given: "results"
    result = site.check_site(out="site", results="results")
    assert result.ok, (
        f"site/ is stale (stale {result.stale}, missing {result.missing}, extra {result.extra}); "
        "run `mjinspect site build` and commit site/"
    )
