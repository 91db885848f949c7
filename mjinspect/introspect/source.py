"""The source text of an env's observation, step, reset and reward code (``describe --source``).

Followed from the unwrapped env's ``_get_obs``, ``step`` and ``reset_model`` through every
method, property and module function they use, so a reader sees exactly the code behind the
observation and the reward.
"""

from __future__ import annotations

import ast
import inspect
import textwrap
from collections.abc import Callable

from gymnasium import Env

from mjinspect.introspect.constructor import task_classes


def _member(cls: type, name: str, own: list[type]) -> Callable | None:
    """The function behind ``cls.<name>`` if one of the task's own classes ``own`` defines it
    (not Gymnasium's framework classes)."""
    if hasattr(Env, name):
        return None
    for owner in cls.__mro__:
        if name in vars(owner):
            if owner not in own:
                return None
            member = vars(owner)[name]
            if isinstance(member, property):
                return member.fget
            if isinstance(member, (staticmethod, classmethod)):
                return member.__func__
            if inspect.isfunction(member):
                return member
            func = getattr(member, "func", None)  # functools.cached_property
            return func if inspect.isfunction(func) else None
    return None


def _source(func: Callable) -> str | None:
    try:
        return textwrap.dedent(inspect.getsource(func))
    except (OSError, TypeError):
        return None


def env_source(env: Env) -> dict[str, str]:
    """Source text of the env's observation, step, reset and reward code.

    Starting from ``_get_obs``, ``step`` and ``reset_model`` of the unwrapped env, every
    ``self.<name>`` that is a method or property defined on one of the task's own classes (not
    Gymnasium's framework classes), and every plain function of the same module called by name,
    is followed recursively. The ``gymnasium.Env`` API (``render``, ``close`` …) is not followed.

    Args:
        env: any Gymnasium env.

    Returns:
        ``{name: dedented source}`` in discovery order; a member whose source Python cannot find
        is left out.
    """
    return _follow(env, ("_get_obs", "step", "reset_model"))


def self_reads(env: Env, roots: tuple[str, ...] = ("_get_obs",)) -> set[str]:
    """The names ``self.<name>`` loaded by the code behind ``roots`` (by default the
    observation's ``_get_obs``), followed as `env_source` follows it.

    Args:
        env: any Gymnasium env.
        roots: the unwrapped env's methods to start from.

    Returns:
        Every attribute name read from ``self`` (``_target_pos`` in Meta-World's
        ``_get_pos_goal``), methods and properties included; empty when no root has source.
    """
    names: set[str] = set()
    for text in _follow(env, roots).values():
        try:
            tree = ast.parse(text)
        except SyntaxError:
            continue
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Attribute)
                and isinstance(node.ctx, ast.Load)
                and isinstance(node.value, ast.Name)
                and node.value.id == "self"
            ):
                names.add(node.attr)
    return names


def _follow(env: Env, roots: tuple[str, ...]) -> dict[str, str]:
    """``{name: source}`` of ``roots`` and every own member and module function they reach."""
    cls = type(env.unwrapped)
    own = task_classes(env.unwrapped)
    sources: dict[str, str] = {}
    queue: list[tuple[str, Callable]] = []
    for name in roots:
        for owner in cls.__mro__:
            if name in vars(owner) and inspect.isfunction(vars(owner)[name]):
                queue.append((name, vars(owner)[name]))
                break
    seen = {name for name, _ in queue}
    while queue:
        name, func = queue.pop(0)
        text = _source(func)
        if text is None:
            continue
        sources[name] = text
        try:
            tree = ast.parse(text)
        except SyntaxError:
            continue
        for node in ast.walk(tree):
            found: Callable | None = None
            if (
                isinstance(node, ast.Attribute)
                and isinstance(node.value, ast.Name)
                and node.value.id == "self"
            ):
                ref = node.attr
                found = _member(cls, ref, own)
            elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Load):
                ref = node.id
                candidate = getattr(func, "__globals__", {}).get(ref)
                if inspect.isfunction(candidate) and candidate.__module__ == func.__module__:
                    found = candidate
            else:
                continue
            if found is not None and ref not in seen:
                seen.add(ref)
                queue.append((ref, found))
    return sources
