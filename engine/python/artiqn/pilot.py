"""The trained pilot: one observation -> the paper's decision (CVaR action, RTV, EWAF alpha,
the return distribution per action), the same dict ``artiqn decide --json`` prints; and model
headers and the Table II suite, the same rows as ``artiqn eval --json``."""
import os

import numpy as np

from . import _core


def _path(p, name):
    if not isinstance(p, (str, os.PathLike)):
        raise TypeError(f"{name}: must be a path")
    return os.fspath(p)


class Pilot:
    """A model file flying. ``decide(obs)`` adapts alpha with EWAF (ART-IQN) unless an alpha is
    given; ``reset()`` starts a new episode (EWAF back to risk-neutral, the observation history
    cleared); ``rollout(env)`` flies one episode of a ``NavEnv`` and returns numpy arrays."""

    def __init__(self, model_path, seed=0):
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError("seed: must be an int >= 0")
        self._core = _core.PilotCore(_path(model_path, "model_path"), int(seed))

    @property
    def algo(self):
        return self._core.algo

    @property
    def preset(self):
        """The preset the model was trained in: build its NavEnv with it."""
        return self._core.preset

    def decide(self, obs, alpha=None):
        return self._core.decide(np.asarray(obs, np.float32), None if alpha is None else float(alpha))

    def reset(self):
        self._core.reset()

    def rollout(self, env, seed=None, alpha=None, stage=1):
        core = getattr(env, "_core", None)
        if not isinstance(core, _core.EnvCore):
            raise TypeError("env: must be an artiqn.NavEnv")
        return self._core.rollout(core, seed, None if alpha is None else float(alpha), stage)


def model_info(path):
    """A model file's header (architecture, preset, seed, frames, EWAF tuning...) as a dict."""
    return _core.model_info(_path(path, "path"))


def table2(iqn=None, dqn=None, n_obs=(2, 6, 12), episodes=100, seed=2022, threads=2, eta=None,
           preset=None):
    """The paper's Table II on identical seeded worlds: one dict per (agent, n_obs), as the rows
    of ``artiqn eval --json``."""
    return _core.table2(None if iqn is None else _path(iqn, "iqn"),
                        None if dqn is None else _path(dqn, "dqn"), list(n_obs), episodes, seed,
                        threads, eta, preset)
