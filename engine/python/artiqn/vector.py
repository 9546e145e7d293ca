"""VectorNavEnv: N navigation environments stepped together in C++ with the GIL released
(optionally split over two threads), with Gymnasium's vector API and its "next step" autoreset:
an environment that ended is reset by the following ``step``, which ignores its action and
returns its first observation with reward 0."""
import numpy as np

from . import _core
from ._spaces import Box, Discrete, HAVE_GYMNASIUM, MultiDiscrete, VectorEnvBase, observation_bounds
from .env import _config_json, _map_json, _seed_or_entropy

if HAVE_GYMNASIUM:
    from gymnasium.vector import AutoresetMode
    _AUTORESET = {"autoreset_mode": AutoresetMode.NEXT_STEP}
else:
    _AUTORESET = {"autoreset_mode": "NextStep"}


class VectorNavEnv(VectorEnvBase):
    """``num_envs`` copies of ``NavEnv(preset, scenario, n_obs, config=config)``; environment i is
    seeded with ``seed + i``. ``threads=2`` steps the two halves on two cores (from 256
    environments up). Infos: ``{"outcome": codes, "_outcome": mask}`` with codes indexing
    ``artiqn.OUTCOMES``."""

    metadata = {"render_modes": [], **_AUTORESET}

    def __init__(self, num_envs, preset="paper", scenario="train", n_obs=None, seed=None,
                 config=None, map=None, threads=1):
        if isinstance(scenario, dict):
            scenario, map = "map", scenario
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)):
            raise TypeError("num_envs: must be an int")
        self._core = _core.VectorEnvCore(int(num_envs), preset, scenario,
                                         None if n_obs is None else int(n_obs), _map_json(map),
                                         _config_json(config), _seed_or_entropy(seed), int(threads))
        self.num_envs = int(num_envs)
        probe = _core.EnvCore(preset, scenario, None if n_obs is None else int(n_obs),
                              _map_json(map), _config_json(config), 0)
        low, high = observation_bounds(probe.arena_half_width_m, probe.laser_range_m,
                                       probe.v_max_mps * probe.dt_s)
        self.single_observation_space = Box(low, high, dtype=np.float32)
        self.single_action_space = Discrete(_core.NUM_ACTIONS)
        self.observation_space = Box(np.tile(low, (self.num_envs, 1)),
                                     np.tile(high, (self.num_envs, 1)), dtype=np.float32)
        self.action_space = MultiDiscrete(np.full(self.num_envs, _core.NUM_ACTIONS))
        self.render_mode = None
        self.closed = False

    def reset(self, *, seed=None, options=None):
        stage = 1
        if options is not None:
            if not isinstance(options, dict) or set(options) - {"stage"}:
                raise ValueError("options: only {'stage': 1 or 2}")
            stage = options.get("stage", 1)
        seeds = None
        if seed is not None:
            if isinstance(seed, (list, tuple, np.ndarray)):
                seeds = [_seed_or_entropy(s) for s in seed]
                if len(seeds) != self.num_envs:
                    raise ValueError(f"seed: give one seed or {self.num_envs} of them")
            else:
                first = _seed_or_entropy(seed)
                seeds = [first + i for i in range(self.num_envs)]
            seeds = np.asarray(seeds, np.uint64)
        obs = self._core.reset(seeds, stage)
        return obs, {}

    def step(self, actions):
        obs, rewards, terminated, truncated, outcomes = self._core.step(np.asarray(actions))
        return obs, rewards, terminated, truncated, {"outcome": outcomes,
                                                     "_outcome": np.ones(self.num_envs, bool)}

    def close(self, **kwargs):
        self.closed = True
