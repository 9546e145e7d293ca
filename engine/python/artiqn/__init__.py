"""ART-IQN Flight Lab from Python: the paper's 2D nano-drone navigation task as a Gymnasium
environment (single and vectorised, stepped in C++), the trained pilot (IQN with CVaR, RTV and
EWAF) and the Table II evaluation.

    import artiqn
    env = artiqn.NavEnv(preset="paper", scenario="eval", n_obs=6, seed=1)
    obs, info = env.reset(seed=1)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

    pilot = artiqn.Pilot("models/iqn-s1.model")
    episode = pilot.rollout(artiqn.NavEnv(preset=pilot.preset, scenario="eval"), seed=3)

With Gymnasium installed, ``gymnasium.make("artiqn/Nav-v0")`` and ``"artiqn/NavEval-v0"`` work.
"""
from . import _core
from ._core import NUM_ACTIONS, OBS_DIM, OUTCOMES, build_revision, eval_world_seed
from .env import NavEnv
from .pilot import Pilot, model_info, table2
from .vector import VectorNavEnv

__all__ = ["NavEnv", "VectorNavEnv", "Pilot", "model_info", "table2", "NUM_ACTIONS", "OBS_DIM",
           "OUTCOMES", "build_revision", "eval_world_seed"]


def _register():
    try:
        import gymnasium
    except ImportError:
        return
    registered = gymnasium.envs.registration.registry
    if "artiqn/Nav-v0" not in registered:
        gymnasium.register(id="artiqn/Nav-v0", entry_point="artiqn.env:NavEnv",
                           kwargs={"scenario": "train"})
    if "artiqn/NavEval-v0" not in registered:
        gymnasium.register(id="artiqn/NavEval-v0", entry_point="artiqn.env:NavEnv",
                           kwargs={"scenario": "eval", "n_obs": 6})


_register()
