"""NavEnv: the paper's navigation task with Gymnasium's Env API. Each step runs in C++
(artiqn._core.EnvCore); this class only shapes Gymnasium's return values."""
import json

import numpy as np

from . import _core
from ._spaces import Box, Discrete, EnvBase, observation_bounds

_SCENARIOS = ("train", "eval", "representative", "ushape", "room1", "room2", "room3", "map")


def _map_json(m):
    if m is None:
        return ""
    if isinstance(m, str):
        return m
    if isinstance(m, dict):
        return json.dumps(m)
    raise TypeError("map: must be a dict or a JSON string")


def _config_json(config):
    if config is None:
        return ""
    if not isinstance(config, dict):
        raise TypeError("config: must be a dict of environment settings (e.g. {'dt_s': 0.1})")
    return json.dumps(config)


def _seed_or_entropy(seed, name="seed"):
    if seed is None:
        return int(np.random.SeedSequence().entropy % (1 << 63))
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"{name}: must be an int or None")
    if seed < 0:
        raise ValueError(f"{name}: must be >= 0")
    return int(seed)


class NavEnv(EnvBase):
    """The 2D nano-drone navigation task (Section III-C of the paper).

    preset: "paper", "reference" or "lab" (the reference's environment); scenario: "train"
    (random worlds of the curriculum, stage 1 or 2 from ``reset(options={"stage": 2})``),
    "eval" (the fixed start, ``n_obs`` obstacles, default 6), "representative", "ushape",
    "room1".."room3", or a map (a dict or JSON string in the engine's map format, also given
    as ``scenario="map", map=...``); config: EnvConfig fields over the preset.

    Observation: [px, py, d_g, r(+x), r(+y), r(-x), r(-y)] (float32); action: one of 12
    velocity commands. A goal or a collision is ``terminated``, the step limit ``truncated``;
    ``info`` holds the outcome, d_g and the closest obstacle distance.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, preset="paper", scenario="train", n_obs=None, seed=None, config=None,
                 render_mode=None, map=None):
        if isinstance(scenario, dict):
            scenario, map = "map", scenario
        if not isinstance(preset, str):
            raise TypeError("preset: must be a string")
        if not isinstance(scenario, str):
            raise TypeError("scenario: must be a string or a map dict")
        if n_obs is not None and (isinstance(n_obs, bool) or not isinstance(n_obs, (int, np.integer))):
            raise TypeError("n_obs: must be an int or None")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self._core = _core.EnvCore(preset, scenario, None if n_obs is None else int(n_obs),
                                   _map_json(map), _config_json(config), _seed_or_entropy(seed))
        self._seeded = seed is not None
        low, high = observation_bounds(self._core.arena_half_width_m, self._core.laser_range_m,
                                       self._core.v_max_mps * self._core.dt_s)
        self.observation_space = Box(low, high, dtype=np.float32)
        self.action_space = Discrete(_core.NUM_ACTIONS)
        self._obs = None

    def _info(self, obs, outcome="running"):
        return {"outcome": outcome, "d_g": float(obs[2]), "clearance_m": self._core.clearance_m,
                "steps": self._core.steps}

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        stage = 1
        if options is not None:
            if not isinstance(options, dict):
                raise TypeError("options: must be a dict")
            unknown = set(options) - {"stage"}
            if unknown:
                raise ValueError(f"options: unknown key {sorted(unknown)[0]!r} (only 'stage')")
            stage = options.get("stage", 1)
        if seed is not None:
            seed = _seed_or_entropy(seed)
        obs = self._core.reset(seed, stage)
        self._obs = obs
        return obs, self._info(obs)

    def step(self, action):
        obs, reward, outcome, _ = self._core.step(action)
        self._obs = obs
        terminated = outcome == 1 or outcome == 2
        truncated = outcome == 3
        return obs, reward, terminated, truncated, self._info(obs, _core.OUTCOMES[outcome])

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        return self._core.render_rgb(400)

    @property
    def world(self):
        """The current episode's world as the engine's map JSON (a dict)."""
        return json.loads(self._core.world_json)

    @property
    def position(self):
        return self._core.position
