"""What each family's tasks are judged by, from the families' catalogue: ``families.toml``
``[family.success]`` names the info key, its protocol and where the protocol comes from.

Read here, by the benchmarks, and not by `mjinspect.introspect.families`: a task's describe report
does not depend on how runs of it are judged, so the catalogue's success tables leave the
introspection code (and so every committed report's key) as it was.
`mjinspect.agents.common.SuccessRule` computes the protocols.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from mjinspect.introspect.families import Family, families_data


@dataclass(frozen=True)
class Success:
    """A family's success key and protocol (``families.toml`` ``[family.success]``)."""

    key: str
    protocol: str  # last | any | more_steps_than | none_left
    source: str  # where the protocol comes from
    steps: int | None = None  # for more_steps_than
    steps_by_prefix: tuple[tuple[str, int], ...] = ()  # ids beginning so take their own count

    def steps_for(self, env_id: str) -> int | None:
        """The step count of ``env_id``: its prefix's own, else the family's."""
        for prefix, n in self.steps_by_prefix:
            if env_id.startswith(prefix):
                return n
        return self.steps


def family_success(family: Family | str) -> Success | None:
    """The success of ``family`` (a `Family` or its name), or None where it is judged by its
    return alone (Gymnasium MuJoCo, dm_control) or the catalogue does not know it."""
    name = family if isinstance(family, str) else family.name
    entry = next((f for f in families_data()["family"] if f["name"] == name), None)
    return None if entry is None else _success(entry)


def _success(family: dict[str, Any]) -> Success | None:
    data = family.get("success")
    if data is None:
        return None
    return Success(
        key=data["key"],
        protocol=data["protocol"],
        source=data["source"],
        steps=data.get("steps"),
        steps_by_prefix=tuple(data.get("steps_by_prefix", {}).items()),
    )
