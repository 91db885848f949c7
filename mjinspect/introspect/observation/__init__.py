"""The observation layout of a Gymnasium MuJoCo env, derived from the live env and verified.

For every index of ``env.unwrapped._get_obs()`` the layout says which ``MjData`` element feeds it
(``field`` and the flat, row-major ``element`` index into that array), the entity it belongs to,
the component, the transform (identity, sin, cos, clip, scale, difference) and the physical unit.
Nothing is typed in per env: the layout is found by probing.

- `fields`: the ``MjData`` field catalogue, and what one element of a field is (entity, component,
  unit) in a live model.
- `probe`: `derive_layout`, by writing chosen values into ``MjData`` (`screen`) and fitting
  transforms (`fit`).
- `screen`: the probes — which elements each index depends on, and the values of the fit.
- `fit`: one index fitted to the elements it depends on, and the row that fit makes.
- `sources`: indices fed by an env attribute or by the previous step's observation.
- `derived`: indices MuJoCo derives (Jacobian velocities, Euler angles, positions in another
  frame, distances), fitted on physically consistent states.
- `rivals`: those fits told apart on states that break coincidences (one operand moved or rotated
  alone, pushed past clip bounds); the one that survives is kept, saying why.
- `steppath`: what ``step()`` and ``reset()`` return against the observer, per index (a clip
  applied in ``step()`` only, noise, a copy of another index), on crafted observer values.
- `units`: `finalize`, the one place a row's unit is computed from what it reads and how (a
  velocity × the env's step is per step, a length over a fixed model length unitless …), and
  where a difference is put in the order of its value, so that its name follows its sign.
- `verify`: `rebuild`, `verify_layout` on random states, and `observation_report`, which
  derives, verifies (refusing a layout that does not rebuild the observation) and marks.
- `liveness`: the one place that decides *dead* (constant by construction, by a named rule) and
  *idle* (merely still along the rollout).

This package is the introspection layer: it never imports ``mjinspect.render``. The one-line
text of an index (``mjinspect obs``) is ``mjinspect.render.explain``.
"""

from __future__ import annotations

from mjinspect.errors import LayoutError
from mjinspect.introspect.observation.probe import derive_layout
from mjinspect.introspect.observation.verify import (
    observation_report,
    rebuild,
    verify_layout,
)

__all__ = [
    "LayoutError",
    "derive_layout",
    "rebuild",
    "verify_layout",
    "observation_report",
]
