"""The "Use in code" page's examples run, and print what the page says (doctest)."""

from __future__ import annotations

import doctest

from conftest import use_package

import mjinspect
from mjinspect.introspect.versions import versions
from mjinspect.render.markdown import render


def test_the_use_in_code_page_examples_print_what_they_say():
    use_package("gymnasium_robotics")  # the page lays out PointMaze_UMaze-v3
    text = render("site/use_in_code.md.j2", versions=versions())
    parser = doctest.DocTestParser()
    test = parser.get_doctest(text, {"mjinspect": mjinspect}, "use-in-code.md", None, 0)
    assert len(test.examples) >= 30  # the page is made of examples, and all of them are run
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    out: list[str] = []
    runner.run(test, out=out.append)
    assert runner.failures == 0, "".join(out)


def test_the_api_reference_names_objects_that_exist():
    text = render("site/api.md.j2", versions=versions())
    targets = [line[4:].strip() for line in text.splitlines() if line.startswith("::: ")]
    assert "mjinspect.layout" in targets and "mjinspect.wrappers.SelectObservation" in targets
    for target in targets:
        module, _, name = target.rpartition(".")
        obj = mjinspect if module == "mjinspect" else __import__(module, fromlist=[name])
        assert getattr(obj, name).__doc__, target
