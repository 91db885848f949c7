"""The env of another reward variant than the audited id's, built and measured: `make_variants`
(for `mjinspect.audit.check.dense`, which judges the docstring's claims on what it returns).

The site audits one id per class (Adroit's ``…Sparse-v1``, the sparse Maze, Fetch and Shadow
Hand ids), while their docstrings describe the ``dense`` reward too. A claim said of the other
variant is judged on that variant's env: the id the registry holds for it (same entry point and
kwargs, ``reward_type`` the variant's), else the audited id made with ``reward_type`` set. Which
is found from the registry's kwargs, never from the ids' strings.

What is measured, each exactly or not at all:

- `Variant.goal_shape`: a goal-conditioned env's ``compute_reward`` as a function of the goal
  distance (`mjinspect.introspect.reward.goal`'s probe, around the first reset's goal);
- `Variant.distance`: the reward ``step()`` returns when a root body of the model (a child of the
  world: the hand's ``forearm``, a pen) is translated by ``s`` along a horizontal direction, with
  ``step()``'s simulation replaced by ``mj_forward`` (the reward is then a function of the state
  set, and nothing moves between the states compared). ``r(s) = c + w·√(A + B·s + s²)`` — the
  reward of one distance from a point the translation moves to a point it does not — is solved
  for exactly (``r² = 2c·r + w²s² + w²B·s + w²A − c²`` is linear in its unknowns) and accepted
  only when every sample fits to 1e-9: then ``w`` is the distance's weight, and the model's frames
  whose distance has that value and slope are named;
- `Variant.velocity`: the same reward with ``qvel = s·v`` (v a unit vector): ``r(s) − r(0) =
  p₁·s + p₂·s²`` fitted exactly says whether the velocity enters as a norm (p₁) or squared (p₂);
- `Variant.root_bodies` and `Variant.root_names`: the model's root bodies, and the names of the
  bodies and sites under each (what the audit ties a bullet's words to).
"""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

_STEPS = np.array([-0.03, -0.015, 0.01, 0.02, 0.035, 0.05, 0.07, 0.09])
_SPEEDS = np.array([0.25, 0.5, 1.0, 2.0, 3.0])
_DIRECTION = np.array([0.8, 0.6, 0.0])  # horizontal: heights (a pen dropped, a ball lifted) stay
_EXACT = 1e-9


@dataclass(frozen=True)
class DistanceResponse:
    """How the reward changes when one root body is translated (see the module docstring)."""

    root: str  # the translated root body
    weight: float | None  # w: None when the reward is not one distance's c + w·d
    pairs: tuple[tuple[str, str], ...] = ()  # frames (moved, fixed) whose distance fits
    distance: float | None = None  # that distance at the reset state
    why: str | None = None  # why no weight was measured


@dataclass(frozen=True)
class VelocityResponse:
    """``r(s·v) − r(0) = linear·s + quadratic·s²`` over speeds s, or why it is not that."""

    linear: float | None
    quadratic: float | None
    why: str | None = None


def variant_target(env_id: str, variant: str) -> tuple[str, dict[str, Any]] | None:
    """The registered id of ``env_id``'s ``variant`` (same entry point and kwargs but
    ``reward_type``) and the kwargs to make it with; else ``env_id`` with ``reward_type`` set
    when its class takes that argument; None when neither is known."""
    import inspect

    from gymnasium.envs.registration import load_env_creator, parse_env_id, registry

    spec = registry.get(env_id)
    if spec is None:
        return None
    kwargs = {k: v for k, v in spec.kwargs.items() if k != "reward_type"}
    version = parse_env_id(env_id)[2]
    found = []
    for other_id, other in registry.items():
        said = other.kwargs.get("reward_type")
        if other.entry_point != spec.entry_point or not isinstance(said, str):
            continue
        rest = {k: v for k, v in other.kwargs.items() if k != "reward_type"}
        with contextlib.suppress(Exception):  # kwargs that do not compare (arrays)
            if said.lower() == variant and bool(rest == kwargs):
                found.append((parse_env_id(other_id)[2] != version, other_id))
    if found:
        return min(found)[1], {}
    try:
        creator = load_env_creator(spec.entry_point)
        takes = "reward_type" in inspect.signature(creator).parameters
    except Exception:  # noqa: BLE001 - an entry point that does not import: unknown
        return None
    return (env_id, {"reward_type": variant}) if takes else None


class Variant:
    """One reward variant's env, built on first use (and kept for the audit's probes)."""

    def __init__(self, env_id: str, kwargs: dict[str, Any], seed: int = 0) -> None:
        self.env_id, self.kwargs, self.seed = env_id, kwargs, seed
        self.label = env_id + "".join(f", {k}={v!r}" for k, v in kwargs.items())
        self._env: Any = None
        self._why: str | None = None
        self._goal: Any = None
        self._distances: dict[str, DistanceResponse] = {}
        self._velocity: VelocityResponse | None = None

    def _built(self) -> Any:
        if self._env is None and self._why is None:
            import gymnasium

            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    env = gymnasium.make(self.env_id, **self.kwargs)
                    self._obs, self._info = env.reset(seed=self.seed)
                self._env = env
            except Exception as exc:  # noqa: BLE001 - the env's own code: the claim stays open
                self._why = f"making {self.label} raised {type(exc).__name__}: {exc}"
        return self._env

    @property
    def why(self) -> str | None:
        """Why the env could not be made (None: it was, or it was not tried yet)."""
        self._built()
        return self._why

    def goal_shape(self) -> Any:
        """The `GoalShape` of the env's ``compute_reward`` (an array goal only), or None."""
        if self._goal is None and self._built() is not None:
            from mjinspect.introspect.reward.goal import reset_goal_shape

            shape = reset_goal_shape(self._env, self._obs, self._info, self.seed)
            self._goal = shape if shape is not None else False
        return self._goal or None

    # ------------------------------------------------------------------ the model's roots

    def root_names(self) -> dict[str, set[str]]:
        """Each root body of the model (a child of the world) → the lower-cased parts (split at
        ``_``) of the names of every body and site in its subtree (``S_handle`` → ``s``,
        ``handle``), roots in the order their first body or site comes; empty when the env
        has no MjModel. The audit ties a docstring's words to a root with it."""
        import mujoco

        got = self._physics()
        if got is None:
            return {}
        _, model, _ = got
        named: dict[str, set[str]] = {}
        kinds = (
            (mujoco.mjtObj.mjOBJ_BODY, model.nbody, None),
            (mujoco.mjtObj.mjOBJ_SITE, model.nsite, model.site_bodyid),
        )
        for kind, count, body_of in kinds:
            for i in range(count):
                body = i if body_of is None else int(body_of[i])
                root = int(model.body_rootid[body])
                if root == 0:
                    continue
                name = mujoco.mj_id2name(model, kind, i) or ""
                parts = {p.lower() for p in name.split("_")}
                root_name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, root) or ""
                named.setdefault(root_name, set()).update(parts)
        return named

    def root_bodies(self) -> list[str]:
        """The names of the model's root bodies (children of the world), in body order; empty
        when the env has no MjModel."""
        import mujoco

        got = self._physics()
        if got is None:
            return []
        _, model, _ = got
        return [
            mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or ""
            for b in range(1, model.nbody)
            if model.body_parentid[b] == 0
        ]

    # ------------------------------------------------------------------ step()'s reward

    def _physics(self) -> tuple[Any, Any, Any] | None:
        import mujoco

        env = self._built()
        root = getattr(env, "unwrapped", None)
        model, data = getattr(root, "model", None), getattr(root, "data", None)
        if not isinstance(model, mujoco.MjModel) or not isinstance(data, mujoco.MjData):
            return None
        return root, model, data

    def _reward_at(self, set_state: Callable[[Any, Any], None]) -> float:
        """``step()``'s reward, zero action, from the reset state changed by ``set_state``,
        its simulation replaced by ``mj_forward`` (and everything put back after)."""
        import mujoco

        from mjinspect.introspect.envstate import put_back, snapshot
        from mjinspect.introspect.state import restore, save

        got = self._physics()
        assert got is not None
        root, model, data = got
        body_pos = model.body_pos.copy()
        saved, attrs = save(model, data, whole=True), snapshot(self._env)

        def forward(ctrl: Any, n_frames: int) -> None:
            data.ctrl[:] = ctrl
            mujoco.mj_forward(model, data)

        try:
            set_state(model, data)
            mujoco.mj_forward(model, data)
            qpos, qvel = data.qpos.copy(), data.qvel.copy()
            root.do_simulation = forward
            _, reward, *_ = root.step(np.zeros(self._env.action_space.shape))
            if not (np.array_equal(qpos, data.qpos) and np.array_equal(qvel, data.qvel)):
                raise RuntimeError("step() changed the state without do_simulation")
            return float(reward)
        finally:
            with contextlib.suppress(AttributeError):
                del root.do_simulation
            model.body_pos[:] = body_pos
            restore(model, data, saved)
            put_back(attrs)

    def distance(self, root_name: str) -> DistanceResponse:
        """How step()'s reward responds to translating ``root_name`` (see the module docs)."""
        if root_name not in self._distances:
            self._distances[root_name] = self._distance(root_name)
        return self._distances[root_name]

    def _distance(self, root_name: str) -> DistanceResponse:
        import mujoco

        got = self._physics()
        if got is None:
            return DistanceResponse(root_name, None, why=self.why or "the env has no MjData")
        _, model, data = got
        body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, root_name)
        if body < 1 or model.body_parentid[body] != 0:
            return DistanceResponse(root_name, None, why=f"{root_name} is not a root body")
        u = _DIRECTION / np.linalg.norm(_DIRECTION)

        def moved(s: float) -> Callable[[Any, Any], None]:
            def set_state(m: Any, d: Any) -> None:
                m.body_pos[body] = m.body_pos[body] + s * u

            return set_state

        try:
            r0 = self._reward_at(moved(0.0))
            r = np.array([self._reward_at(moved(float(s))) for s in _STEPS])
        except Exception as exc:  # noqa: BLE001 - the env's own code
            return DistanceResponse(root_name, None, why=f"stepping raised {exc}")
        if np.allclose(r, r0, rtol=0, atol=_EXACT * max(1.0, abs(r0))):
            return DistanceResponse(root_name, 0.0)
        s = np.concatenate(([0.0], _STEPS))
        r = np.concatenate(([r0], r))
        design = np.stack([2 * r, s**2, s, np.ones_like(s)], axis=1)
        solution, _, rank, _ = np.linalg.lstsq(design, r**2, rcond=None)
        c, w2, w2b, rest = (float(x) for x in solution)
        scale = max(1.0, float(np.max(np.abs(r**2))))
        if rank < 4 or w2 <= 0 or np.max(np.abs(design @ solution - r**2)) > _EXACT * scale:
            why = "the reward is not c + w·(one distance) of the translation (it did not fit)"
            return DistanceResponse(root_name, None, why=why)
        signs = np.sign(r - c)
        if not (np.all(signs > 0) or np.all(signs < 0)):
            return DistanceResponse(root_name, None, why="the fit changes sign: not a distance")
        w = float(signs[0]) * float(np.sqrt(w2))
        d0 = (r0 - c) / w
        slope = w2b / w2  # B = 2 (p − q)·u
        return DistanceResponse(root_name, w, self._pairs(body, d0, slope, u), float(d0))

    def _pairs(
        self, body: int, d0: float, slope: float, u: np.ndarray
    ) -> tuple[tuple[str, str], ...]:
        """The (moved, fixed) model frames — bodies and sites — at distance ``d0`` whose
        difference has ``2 (p − q)·u == slope``, at the reset state."""
        import mujoco

        _, model, data = self._physics() or (None, None, None)
        mujoco.mj_forward(model, data)
        frames = [
            (f"body {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b)}", b, data.xpos[b])
            for b in range(1, model.nbody)
        ] + [
            (
                f"site {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, i)}",
                int(model.site_bodyid[i]),
                data.site_xpos[i],
            )
            for i in range(model.nsite)
        ]
        inside = [(n, p.copy()) for n, b, p in frames if model.body_rootid[b] == body]
        outside = [(n, p.copy()) for n, b, p in frames if model.body_rootid[b] != body]
        out = []
        for name_p, p in inside:
            for name_q, q in outside:
                diff = p - q
                if abs(np.linalg.norm(diff) - d0) < 1e-6 and abs(2 * diff @ u - slope) < 1e-6:
                    out.append((name_p, name_q))
        return tuple(out)

    def velocity(self) -> VelocityResponse:
        """How step()'s reward responds to the joint velocities scaled along a unit vector."""
        if self._velocity is None:
            self._velocity = self._speed()
        return self._velocity

    def _speed(self) -> VelocityResponse:
        got = self._physics()
        if got is None:
            return VelocityResponse(None, None, self.why or "the env has no MjData")
        _, model, _ = got
        v = np.random.default_rng(self.seed).normal(size=model.nv)
        v /= np.linalg.norm(v)

        def at(s: float) -> Callable[[Any, Any], None]:
            def set_state(m: Any, d: Any) -> None:
                d.qvel[:] = s * v

            return set_state

        try:
            r0 = self._reward_at(at(0.0))
            dr = np.array([self._reward_at(at(float(s))) for s in _SPEEDS]) - r0
        except Exception as exc:  # noqa: BLE001 - the env's own code
            return VelocityResponse(None, None, f"stepping raised {exc}")
        design = np.stack([_SPEEDS, _SPEEDS**2], axis=1)
        (p1, p2), *_ = np.linalg.lstsq(design, dr, rcond=None)
        if np.max(np.abs(design @ np.array([p1, p2]) - dr)) > _EXACT * max(1.0, abs(r0)):
            return VelocityResponse(None, None, "the reward is not p₁‖qvel‖ + p₂‖qvel‖²")
        tidy = [0.0 if abs(x) < _EXACT else float(f"{x:.10g}") for x in (p1, p2)]
        return VelocityResponse(tidy[0], tidy[1])

    def close(self) -> None:
        if self._env is not None:
            with contextlib.suppress(Exception):
                self._env.close()


Variants = Callable[[str], "Variant | None"]


def make_variants(env_id: str) -> Variants:
    """``variant name → its Variant`` for ``env_id`` (each found and built once), or None when
    the registry and the class know no such variant."""
    made: dict[str, Variant | None] = {}

    def variants(variant: str) -> Variant | None:
        if variant not in made:
            target = variant_target(env_id, variant)
            made[variant] = Variant(*target) if target else None
        return made[variant]

    return variants
