"""Gymnasium's spaces when Gymnasium is installed; otherwise two small stand-ins with the same
attributes the environment uses (shape, dtype, low/high or n, sample, contains, seed)."""
import numpy as np

try:
    from gymnasium import Env as EnvBase
    from gymnasium.spaces import Box, Discrete, MultiDiscrete
    from gymnasium.vector import VectorEnv as VectorEnvBase
    HAVE_GYMNASIUM = True
except ImportError:  # numpy only
    HAVE_GYMNASIUM = False

    class EnvBase:
        metadata = {}
        np_random = None

        def reset(self, *, seed=None, options=None):
            if seed is not None or self.np_random is None:
                self.np_random = np.random.default_rng(seed)

        def close(self):
            pass

    class VectorEnvBase:
        metadata = {}

        def close(self):
            pass

    class Box:
        def __init__(self, low, high, shape=None, dtype=np.float32, seed=None):
            self.dtype = np.dtype(dtype)
            self.low = np.broadcast_to(np.asarray(low, self.dtype), shape or np.shape(low)).copy()
            self.high = np.broadcast_to(np.asarray(high, self.dtype), self.low.shape).copy()
            self.shape = self.low.shape
            self._rng = np.random.default_rng(seed)

        def seed(self, seed=None):
            self._rng = np.random.default_rng(seed)

        def sample(self):
            return self._rng.uniform(self.low, self.high).astype(self.dtype)

        def contains(self, x):
            x = np.asarray(x)
            return x.shape == self.shape and bool(np.all(x >= self.low) and np.all(x <= self.high))

    class Discrete:
        def __init__(self, n, seed=None):
            self.n = int(n)
            self.shape = ()
            self.dtype = np.dtype(np.int64)
            self._rng = np.random.default_rng(seed)

        def seed(self, seed=None):
            self._rng = np.random.default_rng(seed)

        def sample(self):
            return np.int64(self._rng.integers(self.n))

        def contains(self, x):
            return int(x) == x and 0 <= int(x) < self.n

    class MultiDiscrete:
        def __init__(self, nvec, seed=None):
            self.nvec = np.asarray(nvec, np.int64)
            self.shape = self.nvec.shape
            self.dtype = np.dtype(np.int64)
            self._rng = np.random.default_rng(seed)

        def seed(self, seed=None):
            self._rng = np.random.default_rng(seed)

        def sample(self):
            return self._rng.integers(self.nvec)

        def contains(self, x):
            x = np.asarray(x)
            return x.shape == self.shape and bool(np.all((x >= 0) & (x < self.nvec)))


def observation_bounds(half_width_m, laser_range_m, step_m):
    """The real bounds of o = [px, py, d_g, r(+x), r(+y), r(-x), r(-y)]: the drone stays within
    the walls but for its last, colliding move (at most one step of v_max * T beyond them), so
    d_g stays below the diagonal plus that step; ranges are clipped to [0, laser range]."""
    reach = half_width_m + step_m
    low = np.array([-reach, -reach, 0, 0, 0, 0, 0], np.float32)
    high = np.array([reach, reach, 2 * np.sqrt(2) * reach] + [laser_range_m] * 4, np.float32)
    return low, high
