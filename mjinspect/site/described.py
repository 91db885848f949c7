"""A described task: its report and pictures, or why either is missing (`Described`); the
build reads each back from the store (`mjinspect.site.store`), the pages are rendered from them."""

from __future__ import annotations

from dataclasses import dataclass

from mjinspect.introspect.report import EnvReport
from mjinspect.site.pictures import PictureSet
from mjinspect.site.tasks import Task


@dataclass(frozen=True)
class Described:
    """A described target: its report and pictures (task pages only)."""

    task: Task
    report: EnvReport | None
    pictures: PictureSet | None = None
    # why the observation section is missing: the derived layout failed its verification
    layout_error: str | None = None
    # why there is no report at all (describe refused the task, or it was not described yet)
    error: str | None = None
    # why its pictures could not be made (the env's own step failed while animating)
    pictures_error: str | None = None
    # the files of ``pictures`` found under docs/ when the pages were rendered (None: every
    # file, as a check compares the committed pages with the full site the manifest records)
    built: frozenset[str] | None = None

    def has(self, path: str) -> bool:
        """Whether the picture file ``path`` (relative to docs/) is there to link."""
        return self.pictures is not None and (self.built is None or path in self.built)

    def missing_pictures(self) -> tuple[str, ...]:
        """The files of ``pictures`` that are not there (none when there are no pictures)."""
        if self.pictures is None:
            return ()
        return tuple(f for f in self.pictures.files() if not self.has(f))
