"""Exploration noise for deterministic policies: Ornstein-Uhlenbeck and Gaussian.

Both draw from the generator they are given (never the global ``np.random``) and return one noise
vector per call, in the actor's [-1, 1] action units (DDPG adds it before scaling to the bounds).

Ornstein-Uhlenbeck, discretized with Euler-Maruyama::

    x_{k+1} = x_k + θ (μ − x_k) dt + σ √dt ε_k,    ε_k ~ N(0, I)

The paper writes the dt = 1 form as ``N_{t+1} = (1 − β) N_t − μ + σ (W_{t+1} − W_t)``; its ``− μ``
must be ``+ β μ`` for μ to be the asymptotic mean it says it is (the two agree for its μ = 0).
This AR(1) process has the exact stationary standard deviation
``σ √dt / √(θ dt (2 − θ dt))`` (see ``ou_stationary_std``), which tends to the continuous-time value
``σ / √(2θ)`` as dt → 0; at dt = 1, θ = 0.15 the exact value is 3.8 % larger than σ/√(2θ).
"""

from __future__ import annotations

import math

import numpy as np


def ou_stationary_std(*, theta: float, sigma: float, dt: float) -> float:
    """Exact stationary std of the Euler-Maruyama OU process above (requires 0 < θ dt < 2)."""
    a = theta * dt
    if not 0.0 < a < 2.0:
        raise ValueError(f"theta*dt must be in (0, 2) for a stationary process, got {a}")
    return sigma * math.sqrt(dt) / math.sqrt(a * (2.0 - a))


class OrnsteinUhlenbeckNoise:
    """Temporally correlated noise; call ``reset`` at the start of every episode.

    Args:
        size: dimension of the noise vector (the action dimension).
        theta: mean-reversion rate θ.
        mu: asymptotic mean μ (also the state after ``reset``).
        sigma: diffusion scale σ.
        dt: time step of the discretization.
        rng: the run's generator.
        dtype: dtype of the returned vectors.
    """

    def __init__(
        self,
        size: int,
        *,
        theta: float,
        mu: float,
        sigma: float,
        dt: float,
        rng: np.random.Generator,
        dtype: type[np.floating] = np.float32,
    ) -> None:
        if theta <= 0 or dt <= 0 or sigma < 0:
            raise ValueError(f"need theta > 0, dt > 0, sigma >= 0; got {theta=}, {dt=}, {sigma=}")
        self.theta = float(theta)
        self.mu = float(mu)
        self.sigma = float(sigma)
        self.dt = float(dt)
        self.rng = rng
        self.dtype = np.dtype(dtype)
        self.state = np.full(int(size), self.mu, dtype=self.dtype)
        self._eps = np.zeros(int(size), dtype=self.dtype)

    def reset(self) -> None:
        """Restart the process at μ."""
        self.state[...] = self.mu

    def sample(self) -> np.ndarray:
        """Advance one step and return the new state, shape ``(size,)`` (a fresh array)."""
        self.rng.standard_normal(out=self._eps, dtype=self.dtype)
        self.state += self.theta * self.dt * (self.mu - self.state)
        self.state += (self.sigma * math.sqrt(self.dt)) * self._eps
        return self.state.copy()


class GaussianNoise:
    """Independent N(μ, σ²) noise per step; ``reset`` does nothing (kept for a common interface).

    Args:
        size: dimension of the noise vector.
        mu: mean.
        sigma: standard deviation.
        rng: the run's generator.
        dtype: dtype of the returned vectors.
    """

    def __init__(
        self,
        size: int,
        *,
        mu: float,
        sigma: float,
        rng: np.random.Generator,
        dtype: type[np.floating] = np.float32,
    ) -> None:
        if sigma < 0:
            raise ValueError(f"sigma must be >= 0, got {sigma}")
        self.mu = float(mu)
        self.sigma = float(sigma)
        self.rng = rng
        self.size = int(size)
        self.dtype = np.dtype(dtype)

    def reset(self) -> None:
        """No state to reset."""

    def sample(self) -> np.ndarray:
        """One draw, shape ``(size,)``."""
        x = self.rng.standard_normal(self.size, dtype=self.dtype)
        x *= self.sigma
        x += self.mu
        return x
