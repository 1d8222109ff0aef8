"""PushT's rigid-body physics for users' own policy loops, with gymnasium's API.

``PushTEnv`` runs pcid's C++ PushT table (Chipmunk2D, set up as the environment that recorded the
PushT demonstrations; see ``eval/physics/pusht.h``) behind gymnasium's ``reset`` / ``step``
conventions, without requiring gymnasium::

    env = pcid.PushTEnv()
    obs, info = env.reset(seed=0)          # obs (5,) float64: pusher x, y, block x, y, angle
    for _ in range(300):
        obs, reward, terminated, truncated, info = env.step(policy(obs))   # action (2,) goal
        if terminated or truncated:
            break

Observations follow gym-pusht's ``obs_type="state"``: the angle is wrapped to [0, 2 pi).
``env.state`` is the unwrapped state, as the replay buffer records it, and ``env.set_state``
takes one.
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np

from ._pcid import PushTTable, reset_state

__all__ = ["PushTEnv", "reset_state"]

_TWO_PI = 2.0 * np.pi


class PushTEnv:
    """PushT on pcid's physics, gymnasium-shaped (5-D observation, 2-D action).

    Parameters
    ----------
    max_episode_steps : int
        ``step`` returns ``truncated=True`` from this step on (300, as Sentinel's PushT episodes).
    block_scale, mass_scale, moment_scale, k_p, k_v : float
        The physics' parameters (``pcid::physics::PushTOptions``); the defaults are the reference.
    legacy_set_state : bool
        How a state is set: False (default) as diffusion_policy's PushTEnv (block angle, then
        position); True as gym-pusht and the reference's ``legacy=True`` (position, then angle),
        which is also how the recorded demonstrations were reset.

    Attributes
    ----------
    observation_low, observation_high : ndarray (5,)
        Bounds of the observation: [0, 0, 0, 0, 0] and [512, 512, 512, 512, 2 pi].
    action_low, action_high : ndarray (2,)
        Bounds of the action (a position goal): [0, 0] and [512, 512].
    """

    observation_low = np.zeros(5)
    observation_high = np.array([512.0, 512.0, 512.0, 512.0, _TWO_PI])
    action_low = np.zeros(2)
    action_high = np.full(2, 512.0)
    success_threshold = 0.95

    def __init__(
        self,
        max_episode_steps: int = 300,
        block_scale: float = 1.0,
        mass_scale: float = 1.0,
        moment_scale: float = 1.0,
        k_p: float = 100.0,
        k_v: float = 20.0,
        legacy_set_state: bool = False,
    ) -> None:
        if int(max_episode_steps) < 1:
            raise ValueError("max_episode_steps must be >= 1")
        self.max_episode_steps = int(max_episode_steps)
        self._table = PushTTable(block_scale, mass_scale, moment_scale, k_p, k_v)
        self.legacy_set_state = bool(legacy_set_state)
        self._rng = np.random.default_rng()
        self._steps = 0
        self._last_action: Optional[np.ndarray] = None

    # -- gymnasium's API ----------------------------------------------------------------------
    def reset(
        self, seed: Optional[int] = None, options: Optional[dict] = None
    ) -> tuple[np.ndarray, dict]:
        """Start an episode: a fresh table in the reference's random state for ``seed``.

        ``seed`` in [0, 2**32 - 1] gives the state the reference's reset draws (numpy's
        ``RandomState(seed)``); ``None`` draws a seed. ``options={"reset_to_state": s}`` sets the
        state s (5,) instead. Returns (observation (5,), info).
        """
        if options is not None and options.get("reset_to_state") is not None:
            state = np.asarray(options["reset_to_state"], dtype=np.float64)
        else:
            if seed is None:
                seed = int(self._rng.integers(0, 2**32))
            if not 0 <= int(seed) < 2**32:
                raise ValueError("seed must be in [0, 2**32 - 1]")
            state = reset_state(int(seed))
        self._table.reset_state(state, self.legacy_set_state)
        self._steps = 0
        self._last_action = None
        info = self._info()
        info["is_success"] = False
        return self._observation(), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        """One control step toward the position goal ``action`` (2,).

        Returns (observation (5,), reward, terminated, truncated, info): reward is
        clip(coverage / 0.95, 0, 1), terminated is coverage > 0.95, truncated is reaching
        ``max_episode_steps``; info has coverage, is_success, the unwrapped block pose, the
        pusher's position and velocity and whether the block was touched.
        """
        goal = np.asarray(action, dtype=np.float64)
        if goal.shape != (2,):
            raise ValueError(f"action must have shape (2,), got {goal.shape}")
        self._table.step(goal)
        self._steps += 1
        self._last_action = goal
        coverage = self._table.coverage()
        terminated = bool(coverage > self.success_threshold)
        truncated = self._steps >= self.max_episode_steps
        info = self._info()
        info["coverage"] = coverage
        info["is_success"] = terminated
        reward = float(np.clip(coverage / self.success_threshold, 0.0, 1.0))
        return self._observation(), reward, terminated, truncated, info

    def close(self) -> None:
        """Nothing to release (kept for gymnasium's API)."""

    # -- the physics itself --------------------------------------------------------------------
    @property
    def state(self) -> np.ndarray:
        """(5,) [pusher x, y, block x, y, angle] with the angle unwrapped (the replay's form)."""
        return self._table.state

    def set_state(self, state: Any) -> None:
        """Set (5,) state on the current table: pusher, block angle, block position, 0.01 s."""
        self._table.set_state(np.asarray(state, dtype=np.float64))

    @property
    def pusher_velocity(self) -> np.ndarray:
        """(2,) the pusher's velocity in px/s; settable (the PD law needs it)."""
        return self._table.pusher_velocity

    @pusher_velocity.setter
    def pusher_velocity(self, v: Any) -> None:
        self._table.pusher_velocity = np.asarray(v, dtype=np.float64)

    def coverage(self) -> float:
        """Area of the T inside the goal T over the goal T's area."""
        return self._table.coverage()

    def success(self) -> bool:
        """coverage() > 0.95."""
        return self._table.success()

    def block_polygons(self) -> list[np.ndarray]:
        """[bar (4, 2), stem (4, 2)]: the T's corners in the world at the block's pose."""
        return self._table.block_polygons()

    def goal_polygons(self) -> list[np.ndarray]:
        """[bar (4, 2), stem (4, 2)]: the T's corners at the goal pose (256, 256, pi / 4)."""
        return self._table.goal_polygons()

    # -- helpers -------------------------------------------------------------------------------
    def _observation(self) -> np.ndarray:
        s = self._table.state
        s[4] = s[4] % _TWO_PI
        return s

    def _info(self) -> dict:
        s = self._table.state
        return {
            "pos_agent": s[:2].copy(),
            "vel_agent": self._table.pusher_velocity,
            "block_pose": s[2:].copy(),
            "goal_pose": np.array([256.0, 256.0, np.pi / 4]),
            "block_touched": self._table.block_touched,
        }
