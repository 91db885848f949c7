"""One canonical JSON text and one hash, for every key mjinspect derives from data.

Run-record keys (``results/<env>/<algo>/<key>.json``), the site's cache keys and the names of its
generated assets all come from here, so equal inputs give equal keys everywhere.
"""

from __future__ import annotations

import hashlib
import json
from typing import Any

from mjinspect.report import to_jsonable


def canonical_json(value: Any) -> str:
    """Compact JSON with sorted keys of ``value`` (dataclasses, numpy values and all).

    NaN becomes null and infinities the strings ``"inf"``/``"-inf"``
    (`mjinspect.report.to_jsonable`), so the text is valid JSON and the same value always gives
    the same text.
    """
    return json.dumps(to_jsonable(value), sort_keys=True, separators=(",", ":"), allow_nan=False)


def sha256_hex(data: bytes | str) -> str:
    """The SHA-256 hex digest of ``data`` (a string is hashed as UTF-8)."""
    raw = data.encode() if isinstance(data, str) else data
    return hashlib.sha256(raw).hexdigest()


def digest(value: Any) -> str:
    """The SHA-256 hex digest of ``canonical_json(value)``."""
    return sha256_hex(canonical_json(value))
