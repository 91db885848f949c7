"""The env ids a docstring names (`mjinspect.audit.ids`) against Gymnasium's registry.

An id that is not registered is an ``env_id`` finding, with the versions its name is registered
under or the registered ids closest in spelling; so is an id whose sentence says it makes one
variant ("for `dense` reward … initialized as follows: gym.make('AntMaze_UMaze-v5')") while its
registered spec's kwargs make another (``reward_type='sparse'``). Not judged: an id the Version
History names as an older version than the one the docstring documents, an id of a version a
later note describes, and an id no registered id shares its leading word with (its package may
simply not be installed), each with why.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Mapping, Sequence
from typing import Any

from mjinspect.audit import history as hist
from mjinspect.audit.check.common import Checked, Where
from mjinspect.audit.ids import IdClaim
from mjinspect.audit.result import FindingKind, NotJudged

_WORD = re.compile(r"[A-Z][a-z0-9]*")


def _split(env_id: str) -> tuple[str, int]:
    name, _, version = env_id.rpartition("-v")
    return name, int(version)


def _leading(name: str) -> str:
    m = _WORD.match(name)
    return m.group(0) if m else name


def _not_registered(env_id: str, specs: Mapping[str, Any]) -> str:
    """What the registry has instead of ``env_id``: its name's versions, or close spellings."""
    name, _ = _split(env_id)
    split = (k.rpartition("-v") for k in specs)
    versions = sorted((v for n, _, v in split if n == name and v.isdigit()), key=int)
    if versions:
        listed = ", ".join(f"{name}-v{v}" for v in versions)
        return f"{env_id} is not registered; {name} is registered as {listed}"
    lead, number = _leading(name), _split(env_id)[1]
    pool = [k for k in specs if k.startswith(lead) and k.endswith(f"-v{number}")]
    close = difflib.get_close_matches(env_id, pool, n=3, cutoff=0.6)
    if close:
        return f"{env_id} is not registered; the registered ids closest in spelling: " + ", ".join(
            close
        )
    return f"{env_id} is not registered"


def check_ids(
    a: Checked,
    claims: Sequence[IdClaim],
    specs: Mapping[str, Mapping[str, Any]] | None,
    *,
    documents: int | None,
    later: Sequence[hist.VersionNote],
) -> None:
    """Each id of ``claims`` against ``specs`` (registered id → its kwargs; None: the registry
    was not read, and ids are not read either). ``documents`` is the version the docstring
    documents (its Version History's newest), ``later`` the notes of versions after the
    audited one. An id said wrongly at several lines is one finding over them."""
    if specs is None:
        return
    leads = {_leading(k) for k in specs}

    def known(lead: str) -> bool:  # "Walker" of Walker2d-v5 is
        return any(x.startswith(lead) for x in leads)

    missing: dict[str, list[IdClaim]] = {}
    for c in claims:
        name, number = _split(c.id)
        if c.id in specs:
            _variant(a, c, specs[c.id])
            continue
        if c.history and documents is not None and number < documents:
            why = f"named in the Version History as v{number}, older than v{documents}, documented"
            a.not_judged.append(NotJudged(c.line, c.words, why))
            continue
        note = next((n for n in later if n.version == number), None)
        if note is not None:
            a.not_judged.append(NotJudged(c.line, c.words, hist.cite(note)))
            continue
        if not known(_leading(name)):
            why = f"no registered id begins with {_leading(name)}: its package may not be imported"
            a.not_judged.append(NotJudged(c.line, c.words, why))
            continue
        missing.setdefault(c.id, []).append(c)
    for env_id, found in missing.items():
        a.checked += 1
        first = found[0]
        lines = tuple(sorted({c.line for c in found}))
        a.find(
            FindingKind.ENV_ID,
            Where(first.line, first.section),
            first.words,
            _not_registered(env_id, specs),
            lines=lines if len(lines) > 1 else (),
        )


def _variant(a: Checked, c: IdClaim, kwargs: Mapping[str, Any]) -> None:
    """What the sentence says ``c.id`` makes against its registered kwargs."""
    a.checked += 1
    if c.said is None:
        return
    name, value = c.said
    if name not in kwargs:
        why = f"{c.id}'s registered kwargs do not set {name}: its constructor's default applies"
        a.not_judged.append(NotJudged(c.line, c.words, why))
        return
    a.checked += 1
    if kwargs[name] == value:
        return
    how = "the example makes" if c.code else "the sentence names"
    a.find(
        FindingKind.ENV_ID,
        Where(c.line, c.section),
        c.words,
        f"said to make {name}={value!r}, but {how} {c.id}, registered with {name}={kwargs[name]!r}",
    )
