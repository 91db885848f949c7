"""Action index → the ``MjData`` entries it moves, found by stepping the env; the actuator behind.

Gymnasium's ``MujocoEnv`` writes ``action[i]`` to ``data.ctrl[i]``; other envs do not. Adroit
writes ``act_mean + a·act_rng``, Fetch and Meta-World move a mocap body by a scaled delta
(Meta-World clips the new position to bounds) and drive two gripper actuators from one index.
Nothing is typed in per env or class. Each probe puts the env's ``MjData`` in a chosen state and
calls ``env.step(action)`` under `mjinspect.introspect.physics.intercept_step`; at the step's first
MuJoCo step call on that ``MjData`` the hook reads ``ctrl``, ``mocap_pos``, ``mocap_quat``,
``qfrc_applied`` and ``xfrc_applied`` and stops the step before the physics advances; the state
is then put back (`mjinspect.introspect.state.restore` of the integration state).

The probes, all from the seeded reset state unless said:

- first whole action vectors, from the reset state and others: an env that writes ``action[i]``
  to ``ctrl[i]`` unchanged and nothing else (Gymnasium's ``MujocoEnv``) is done after a few
  (`finders.one_to_one`); any other goes on to
- the midpoint of the bounds, and each index alone over a grid that includes its bounds (a finer
  one where it does not fit): every entry an index moves is fitted as ``offset + scale·a``,
  clipped where it saturates;
- the midpoint action from a state whose written entries are shifted (an entry that is a delta
  on its current value follows the shift), and from two states with other joint positions and
  velocities (an offset that follows a ``qpos``, ``xpos``, ``xquat`` or ``site_xpos`` value is a
  delta on that value: Fetch's mocap starts from the gripper body welded to it, its gripper
  controls from the finger joints' ``qpos``); the related values (the actuator's joint, the
  bodies a mocap is welded to) are tried first;
- for an entry that is a delta on itself, the same from far values of it: a new value clipped to
  bounds (Meta-World's mocap box) shows the bounds;
- the layout so fitted rebuilding every entry on spread action vectors, from two states;
- last, one real step and the midpoint action again: an offset that moved where no ``MjData``
  value says (Franka Kitchen starts from its own last, noisy, reading of ``qpos``) is said to
  vary with the env's state.

The env is reset with the seed before and after probing: a step, even stopped, can change the
env's own Python state (a step counter, a passive checker's flag). Any exception the env raises
is caught; the report then says what could not be probed, and the rows say ``unprobed``.

The modules, in the order they build on each other:

- `found`: what probing finds — an `Entry` per written entry, a `Line` per index's effect on it
  (`fit_line`), the whole layout a `Found`;
- `prober`: the `Prober`, which steps the env from chosen states (`shift_written`,
  `move_joints`, `set_far`) and stops each step at its first MuJoCo call;
- `finders`: the mappings an index may have — `one_to_one`, `affine_lines`, `explain_offset`
  (deltas on ``MjData`` values, a mocap's welded body) and `delta_bounds`;
- `verify`: `predict`, `check` on spread vectors, `offsets_after_a_real_step`;
- `names`: the entities, components and units of the entries;
- `layout`: `probe_layout`, the steps above in order;
- `report`: `action_report`, the rows.
"""

from __future__ import annotations

from mjinspect.introspect.action.report import action_report

__all__ = ["action_report"]
