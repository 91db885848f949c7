"""The introspection core: the only code that reads `MjModel`/`MjData` and the envs that hold them.

A target (an env id with its kwargs, or an MJCF/URDF file) is loaded (`targets`), its physics found
(`physics`), and a report made of it (`describe`): the model (`model`, `labels`), the observation
layout (`observation`), the action layout (`action`), the reward terms (`reward`), the episode
limits every layer of the env imposes (`limits`) and the statistics of a seeded random-policy
rollout (`rollout`), as the frozen dataclasses of `report`.
`families`, `installed` and `versions` say which packages and versions made it.

Every report depends on this package's code and on nothing else of mjinspect's (bar
`mjinspect.errors`, `mjinspect.atomic`, `mjinspect.digest` and `mjinspect.cache`), so the caches of
described reports and layouts are keyed on the source of every module in this package and of
what it imports (`mjinspect.cache.code_digest`), found in the source, never listed by hand.
"""

