"""pcid's PushT physics as a gymnasium environment: ``gymnasium.make("pcid/PushT-v0")``.

``import pcid`` registers ``pcid/PushT-v0`` when gymnasium is installed (``pip install
.[gym]``), so policy code written for gym-pusht's ``gym_pusht/PushT-v0`` with ``obs_type="state"``
runs against pcid's physics unchanged::

    import gymnasium
    import pcid

    env = gymnasium.make("pcid/PushT-v0", render_mode="rgb_array")
    obs, info = env.reset(seed=0)               # obs (5,) float64: pusher x, y, block x, y, angle
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    frame = env.render()                        # (680, 680, 3) uint8

The spaces are gym-pusht's: observation Box([0] * 5, [512, 512, 512, 512, 2 pi], float64), action
Box(0, 512, (2,), float32), a position goal for the pusher's PD controller. ``max_episode_steps``
is 300. ``reset(seed=s)`` starts from the reference's reset draw for ``s`` (``pcid.reset_state``,
numpy's legacy RandomState, as the recorded demonstrations were reset), so ``pcid.PushTEnv``
reset with the same seed gives the same observations step for step; ``reset()`` without a seed
draws one from the environment's generator. ``options={"reset_to_state": s}`` sets the state.

Render modes: ``rgb_array`` (the table as gym-pusht draws it -- walls light grey, goal T light
green, T-block slate grey, pusher royal blue, the last action as a red cross -- at ``visualization_width`` x
``visualization_height``, 680 x 680 by default). It is rasterized here with NumPy, not pygame,
so colours match gym-pusht's but anti-aliasing does not.
"""

from __future__ import annotations

from typing import Any, Optional

import gymnasium
import numpy as np
from gymnasium import spaces

from .physics import PushTEnv

__all__ = ["PushTGymEnv"]

_WHITE = np.array([255, 255, 255], dtype=np.uint8)
_LIGHT_GREEN = np.array([144, 238, 144], dtype=np.uint8)
_SLATE_GREY = np.array([119, 136, 153], dtype=np.uint8)
_ROYAL_BLUE = np.array([65, 105, 225], dtype=np.uint8)
_RED = np.array([255, 0, 0], dtype=np.uint8)
_LIGHT_GREY = np.array([211, 211, 211], dtype=np.uint8)
_PUSHER_RADIUS = 15.0
_WALL_LOW, _WALL_HIGH, _WALL_RADIUS = 5.0, 506.0, 2.0  # the reference's four static segments


def _inside_convex(x: np.ndarray, y: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Which of the points (x, y) lie in the convex polygon ``corners`` (n, 2), either winding."""
    signs = []
    for k in range(len(corners)):
        (ax, ay), (bx, by) = corners[k], corners[(k + 1) % len(corners)]
        signs.append((bx - ax) * (y - ay) - (by - ay) * (x - ax))
    signs = np.stack(signs)
    return np.all(signs >= 0, axis=0) | np.all(signs <= 0, axis=0)


class PushTGymEnv(gymnasium.Env):
    """PushT on pcid's physics with gymnasium's API (see the module docstring).

    Parameters
    ----------
    render_mode : {"rgb_array", None}
    visualization_width, visualization_height : int
        The size of ``render()``'s image (680 x 680, as gym-pusht's).
    **physics
        ``pcid.PushTEnv``'s parameters: block_scale, mass_scale, moment_scale, k_p, k_v,
        legacy_set_state.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        render_mode: Optional[str] = "rgb_array",
        visualization_width: int = 680,
        visualization_height: int = 680,
        **physics: Any,
    ) -> None:
        super().__init__()
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode {render_mode!r}: use one of "
                             f"{self.metadata['render_modes']} or None")
        self.render_mode = render_mode
        self.visualization_width = int(visualization_width)
        self.visualization_height = int(visualization_height)
        # The time limit is gymnasium's TimeLimit wrapper's (max_episode_steps at registration).
        self._env = PushTEnv(max_episode_steps=2**31 - 1, **physics)
        self.observation_space = spaces.Box(
            low=PushTEnv.observation_low, high=PushTEnv.observation_high, dtype=np.float64)
        self.action_space = spaces.Box(low=0, high=512, shape=(2,), dtype=np.float32)
        self._last_action: Optional[np.ndarray] = None

    @property
    def physics(self) -> PushTEnv:
        """The ``pcid.PushTEnv`` underneath (state, set_state, coverage, polygons)."""
        return self._env

    def reset(self, *, seed: Optional[int] = None,
              options: Optional[dict] = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        if seed is None and not (options and options.get("reset_to_state") is not None):
            seed = int(self.np_random.integers(0, 2**32))
        self._last_action = None
        return self._env.reset(seed=seed, options=options)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]:
        self._last_action = np.asarray(action, dtype=np.float64)
        obs, reward, terminated, _, info = self._env.step(self._last_action)
        return obs, reward, terminated, False, info

    def render(self) -> Optional[np.ndarray]:
        if self.render_mode is None:
            return None
        h, w = self.visualization_height, self.visualization_width
        # Pixel centres in table coordinates (512 x 512, y down as pygame draws it).
        y, x = np.mgrid[0:h, 0:w].astype(np.float64)
        x, y = (x + 0.5) * 512.0 / w, (y + 0.5) * 512.0 / h
        image = np.empty((h, w, 3), dtype=np.uint8)
        image[:] = _WHITE
        along = ((x >= _WALL_LOW - _WALL_RADIUS) & (x <= _WALL_HIGH + _WALL_RADIUS)
                 & (y >= _WALL_LOW - _WALL_RADIUS) & (y <= _WALL_HIGH + _WALL_RADIUS))
        near = ((np.abs(x - _WALL_LOW) <= _WALL_RADIUS) | (np.abs(x - _WALL_HIGH) <= _WALL_RADIUS)
                | (np.abs(y - _WALL_LOW) <= _WALL_RADIUS) | (np.abs(y - _WALL_HIGH) <= _WALL_RADIUS))
        image[along & near] = _LIGHT_GREY
        for corners in self._env.goal_polygons():
            image[_inside_convex(x, y, corners)] = _LIGHT_GREEN
        for corners in self._env.block_polygons():
            image[_inside_convex(x, y, corners)] = _SLATE_GREY
        px, py = self._env.state[:2]
        image[(x - px) ** 2 + (y - py) ** 2 <= _PUSHER_RADIUS**2] = _ROYAL_BLUE
        if self._last_action is not None:
            self._draw_cross(image, self._last_action, w, h)
        return image

    @staticmethod
    def _draw_cross(image: np.ndarray, action: np.ndarray, w: int, h: int) -> None:
        """The last action as gym-pusht marks it: a red cross of 8/96 of the image's size."""
        cx, cy = (action / 512.0 * [w, h]).astype(int)
        half, thick = max(1, int(8 / 96 * min(w, h)) // 2), max(1, int(1 / 96 * min(w, h)))
        rows = slice(max(cy - thick // 2, 0), max(cy + thick // 2 + 1, 0))
        cols = slice(max(cx - half, 0), max(cx + half + 1, 0))
        image[rows, cols] = _RED
        image[slice(max(cy - half, 0), max(cy + half + 1, 0)),
              slice(max(cx - thick // 2, 0), max(cx + thick // 2 + 1, 0))] = _RED

    def close(self) -> None:
        self._env.close()
