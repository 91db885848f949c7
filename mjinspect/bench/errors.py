"""The bench layer's errors: one line each, naming the *setting*, never a command-line flag.

Every error is a `BenchError` (a `mjinspect.errors.UserError`), whose message reads well from
Python (``episodes must be at least 1, got 0``). The subclasses carry what went wrong as fields,
so the CLI can say it again in its own words, with its flag names (``--episodes must be at least
1, got 0``).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from mjinspect.errors import UserError


class BenchError(UserError):
    """A bench request that cannot run; one line naming the problem and what to do."""


class NoAlgorithm(BenchError):
    """No algorithm was named."""

    def __init__(self, choices: Sequence[str]) -> None:
        self.choices = tuple(choices)
        super().__init__(f"choose an algorithm: one of {', '.join(self.choices)}")


class TooSmall(BenchError):
    """A count that must be at least ``minimum`` (episodes, steps, jobs, lockstep …)."""

    def __init__(self, setting: str, value: int, minimum: int = 1) -> None:
        self.setting, self.value, self.minimum = setting, value, minimum
        super().__init__(f"{setting} must be at least {minimum}, got {value}")


class TwoBudgets(BenchError):
    """Both an episode and a step budget were given."""

    def __init__(self) -> None:
        super().__init__("give one budget: episodes or steps, not both")


class NoSeeds(BenchError):
    """An empty list of seeds."""

    def __init__(self) -> None:
        super().__init__("give at least one seed")


class UnknownSetting(BenchError):
    """A config field the algorithm does not have, or one that its name fixes."""

    def __init__(self, algo: str, name: str, valid: Sequence[str]) -> None:
        self.algo, self.name, self.valid = algo, name, tuple(valid)
        super().__init__(
            f"unknown setting '{name}' for {algo}: valid names are {', '.join(self.valid)}"
        )


class BadSettingValue(BenchError):
    """A value of the wrong type for a config field; ``expected`` says which type, in words."""

    def __init__(self, name: str, value: Any, expected: str) -> None:
        self.name, self.value, self.expected = name, value, expected
        super().__init__(f"bad value {value!r} for {name}: expected {expected}")


class SettingTwice(BenchError):
    """A config field both fixed and swept."""

    def __init__(self, name: str) -> None:
        self.name = name
        super().__init__(f"{name} is both set and swept; keep one")


class EmptyGrid(BenchError):
    """A swept config field without values."""

    def __init__(self, name: str) -> None:
        self.name = name
        super().__init__(f"the grid of {name} has no values")


class Unwritable(BenchError):
    """A directory results or a report cannot be written to."""

    def __init__(self, path: Path, reason: str) -> None:
        self.path, self.reason = path, reason
        super().__init__(f"cannot write results to '{path}': {reason}")


class NoSuchSweep(BenchError):
    """A sweep name a sweep file does not have."""

    def __init__(self, name: str, path: Path, names: Sequence[str]) -> None:
        self.name, self.path, self.names = name, path, tuple(names)
        super().__init__(
            f"no sweep named '{name}' in '{path}'; its sweeps: {', '.join(self.names)}"
        )


class RayMissing(BenchError):
    """The Ray backend was asked for where Ray is not installed."""

    def __init__(self) -> None:
        super().__init__("the Ray backend needs Ray: pip install 'mjinspect[ray]'")


class RayUnreachable(BenchError):
    """The Ray cluster at ``address`` cannot be reached."""

    def __init__(self, address: str | None, reason: str) -> None:
        self.address, self.reason = address, reason
        super().__init__(
            f"cannot reach the Ray cluster at '{address}': {reason}; start one with "
            "`ray start --head` (Ray >= 2.61 also needs the cluster's token here, in "
            "RAY_AUTH_TOKEN or ~/.ray/auth_token)"
        )


class UnknownBackend(BenchError):
    """A backend other than those in ``choices``."""

    def __init__(self, backend: str, choices: Sequence[str]) -> None:
        self.backend, self.choices = backend, tuple(choices)
        super().__init__(f"unknown backend '{backend}': choose {' or '.join(self.choices)}")


class AddressWithoutRay(BenchError):
    """A cluster address given for a backend other than Ray."""

    def __init__(self) -> None:
        super().__init__("a Ray cluster address goes with the Ray backend")
