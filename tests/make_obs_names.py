"""Write ``tests/data/obs_names.json``: the column names of every buildable v4/v5 id.

``tests/test_api.py`` fails when a name changes and this file was not updated with it: run
``python tests/make_obs_names.py`` on purpose, and the diff of the JSON shows which names moved.
"""

from __future__ import annotations

import json
import sys
import warnings
from pathlib import Path

HERE = Path(__file__).resolve().parent
FIXTURE = HERE / "data" / "obs_names.json"


def current_names() -> dict[str, list[str]]:
    """``{env id: names}`` for every id of ``conftest.BUILDABLE``, derived now."""
    sys.path.insert(0, str(HERE))
    from conftest import BUILDABLE

    import mjinspect

    out = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for env_id in BUILDABLE:
            out[env_id] = list(mjinspect.layout(env_id, cache=False).names)
    return out


def main() -> None:
    from mjinspect.atomic import atomic_write_text

    text = json.dumps(current_names(), indent=1) + "\n"
    atomic_write_text(FIXTURE, text)
    print(f"wrote {FIXTURE}")


if __name__ == "__main__":
    main()
