"""mjinspect: describe MuJoCo tasks exactly, from the live model and env.

The public API (imported lazily, so ``import mjinspect`` stays cheap):

- `describe` — the whole report of an env id or model file (`EnvReport`).
- `layout` — the named, verified observation columns of an env or id (`Layout`).
- `mjinspect.wrappers` — ``NamedObservation`` and ``SelectObservation``.
- the report dataclasses (`EnvReport`, `ObsRow`, `ActionRow` …) and the errors (`UserError`,
  `LayoutError`).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

_EXPORTS = {
    "describe": "mjinspect.api",
    "layout": "mjinspect.api",
    "Layout": "mjinspect.columns",
    "Slice": "mjinspect.columns",
    "EnvReport": "mjinspect.introspect.report",
    "ModelReport": "mjinspect.introspect.report",
    "ObservationReport": "mjinspect.introspect.report",
    "ObsRow": "mjinspect.introspect.report",
    "ActionReport": "mjinspect.introspect.report",
    "ActionRow": "mjinspect.introspect.report",
    "RewardReport": "mjinspect.introspect.report",
    "RolloutStats": "mjinspect.introspect.report",
    "UserError": "mjinspect.errors",
    "LayoutError": "mjinspect.errors",
}

__all__ = [
    "__version__",
    "describe",
    "layout",
    "Layout",
    "Slice",
    "EnvReport",
    "ModelReport",
    "ObservationReport",
    "ObsRow",
    "ActionReport",
    "ActionRow",
    "RewardReport",
    "RolloutStats",
    "UserError",
    "LayoutError",
]

if TYPE_CHECKING:
    from mjinspect.api import describe, layout
    from mjinspect.columns import Layout, Slice
    from mjinspect.errors import LayoutError, UserError
    from mjinspect.introspect.report import (
        ActionReport,
        ActionRow,
        EnvReport,
        ModelReport,
        ObservationReport,
        ObsRow,
        RewardReport,
        RolloutStats,
    )


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'mjinspect' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
