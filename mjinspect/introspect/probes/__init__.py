"""Live probes of an env that `mjinspect.audit` asks for where a report does not say enough:
each builds the env, reads or writes its MjModel/MjData, and returns plain measured data
(dataclasses) that the audit judges docstring claims against.

- `resets` — the reset distribution of ``qpos``/``qvel`` (`ResetSample`) and the element
  states after seeded resets (`StateSample`);
- `variant` — another reward variant's env (`Variant`): its ``compute_reward`` shape and
  ``step()``'s reward under exact state probes (`DistanceResponse`, `VelocityResponse`), and the
  root bodies of its model with the names in their subtrees.
"""
