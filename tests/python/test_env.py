"""NavEnv and VectorNavEnv against Gymnasium's own checker, against the C++ CLI bit for bit,
and against each other; bad arguments raise exceptions that name them."""
import json
import subprocess

import numpy as np
import pytest

import artiqn
from conftest import BINARY, model


def test_gymnasium_check_env_passes_on_both_environments(gymnasium):
    from gymnasium.utils.env_checker import check_env
    for env in (artiqn.NavEnv(scenario="train", seed=1, render_mode="rgb_array"),
                artiqn.NavEnv(scenario="eval", n_obs=6, seed=2, render_mode="rgb_array"),
                gymnasium.make("artiqn/Nav-v0").unwrapped,
                gymnasium.make("artiqn/NavEval-v0").unwrapped):
        check_env(env, skip_render_check=False)
        assert isinstance(env, gymnasium.Env)


def test_spaces_and_terminal_semantics(gymnasium):
    env = artiqn.NavEnv(scenario="eval", n_obs=12, seed=5)
    assert env.action_space == gymnasium.spaces.Discrete(12)
    assert env.observation_space.shape == (7,) and env.observation_space.dtype == np.float32
    seen = set()
    for episode in range(30):
        obs, info = env.reset(seed=100 + episode)
        assert env.observation_space.contains(obs) and info["outcome"] == "running"
        rng = np.random.default_rng(episode)
        while True:
            obs, reward, terminated, truncated, info = env.step(int(rng.integers(12)))
            assert env.observation_space.contains(obs), obs
            assert isinstance(reward, float) and np.isfinite(reward)
            assert info["d_g"] == pytest.approx(float(obs[2]))
            if terminated or truncated:
                break
        # A goal or a collision terminates; only the step limit truncates.
        assert terminated == (info["outcome"] in ("goal", "collision"))
        assert truncated == (info["outcome"] == "timeout")
        seen.add(info["outcome"])
        if info["outcome"] == "collision":
            assert info["clearance_m"] <= 0.05 + 1e-6  # the drone disc touched something
    assert "collision" in seen


def _cli_trace(tmp_path, agent, suite_seed, n_obs, episodes):
    trace = tmp_path / "trace.jsonl"
    out = subprocess.run([BINARY, "eval", "--iqn", model("iqn-s1.model"), "--preset", "paper",
                          "--n-obs", str(n_obs), "--episodes", str(episodes), "--seed",
                          str(suite_seed), "--agents", agent, "--trace", str(trace),
                          "--with-episodes", "--json", "--quiet", "--threads", "1"],
                         check=True, capture_output=True, text=True)
    steps = [json.loads(line) for line in trace.read_text().splitlines()]
    return steps, json.loads(out.stdout)["per_episode"][agent][str(n_obs)]


def test_same_seed_and_actions_give_the_clis_observations_rewards_and_outcomes(tmp_path):
    # The CLI's evaluation flies the pilot; its trace gives the actions, its report the outcome
    # and return of each episode. Replayed here from the same world seed, step by step.
    steps, report = _cli_trace(tmp_path, "IQN(0.5)", 77, 12, 6)
    env = artiqn.NavEnv(preset="paper", scenario="eval", n_obs=12)
    for episode in range(6):
        mine = [s for s in steps if s["episode"] == episode]
        obs, _ = env.reset(seed=artiqn.eval_world_seed(77, 12, episode))
        total = np.float32(0)
        # The trace has a line per decision and a last one for where the episode ended.
        for k, s in enumerate(mine):
            # The CLI's position and ranges, as the same float32 bits.
            assert obs[0] == np.float32(s["x"]) and obs[1] == np.float32(s["y"]), (k, obs, s)
            assert np.array_equal(obs[3:], np.asarray(s["lasers"], np.float32)), (k, obs, s)
            if k == len(mine) - 1:
                break
            obs, reward, terminated, truncated, info = env.step(s["action"])
            total = np.float32(total + np.float32(reward))
            # It ends on the trace's last step, not before.
            assert (terminated or truncated) == (k == len(mine) - 2), (k, len(mine), info)
        assert info["outcome"] == report["outcome"][episode]
        assert total == np.float32(report["return"][episode])
    assert len(set(report["outcome"])) >= 2, report["outcome"]  # more than one kind of ending


def test_the_vector_environment_equals_single_environments_with_next_step_autoreset():
    n = 5
    vec = artiqn.VectorNavEnv(n, scenario="train", seed=40)
    singles = [artiqn.NavEnv(scenario="train") for _ in range(n)]
    obs, _ = vec.reset(seed=40)
    firsts = [s.reset(seed=40 + i)[0] for i, s in enumerate(singles)]
    assert np.array_equal(obs, np.stack(firsts))
    rng = np.random.default_rng(0)
    ended = [False] * n
    resets = 0
    for _ in range(600):
        actions = rng.integers(12, size=n)
        obs, rewards, terminated, truncated, infos = vec.step(actions)
        for i, s in enumerate(singles):
            if ended[i]:  # NEXT_STEP autoreset: this step resets it and ignores its action
                o, _ = s.reset()
                r, te, tr, ended[i] = 0.0, False, False, False
                resets += 1
            else:
                o, r, te, tr, info = s.step(int(actions[i]))
                ended[i] = te or tr
                assert artiqn.OUTCOMES[infos["outcome"][i]] == info["outcome"]
            assert np.array_equal(obs[i], o) and rewards[i] == r
            assert terminated[i] == te and truncated[i] == tr
    assert resets > 0


def test_two_threads_step_the_same_as_one():
    a = artiqn.VectorNavEnv(300, scenario="eval", n_obs=6, seed=9, threads=1)
    b = artiqn.VectorNavEnv(300, scenario="eval", n_obs=6, seed=9, threads=2)
    assert np.array_equal(a.reset(seed=3)[0], b.reset(seed=3)[0])
    rng = np.random.default_rng(1)
    for _ in range(250):
        actions = rng.integers(12, size=300)
        for x, y in zip(a.step(actions), b.step(actions)):
            if isinstance(x, dict):
                assert np.array_equal(x["outcome"], y["outcome"])
            else:
                assert np.array_equal(x, y)


def test_render_draws_the_arena_goal_and_drone():
    env = artiqn.NavEnv(scenario="representative", seed=1, render_mode="rgb_array")
    env.reset()
    img = env.render()
    assert img.shape == (400, 400, 3) and img.dtype == np.uint8
    world = env.world
    half = world["arena_half_width_m"]
    margin, scale = 0.04 * 400, (400 - 2 * 0.04 * 400) / (2 * half)
    gx, gy = world["goal"]
    px = img[int(round(margin + (half - gy) * scale)), int(round(margin + (gx + half) * scale))]
    assert px[1] > px[0] and px[1] > px[2], px  # the goal is drawn green
    assert artiqn.NavEnv(scenario="eval").render() is None  # no render_mode


def test_bad_arguments_raise_exceptions_that_name_them():
    cases = [
        (dict(preset="moon"), ValueError, "preset"),
        (dict(scenario="space"), ValueError, "scenario"),
        (dict(scenario="train", n_obs=3), ValueError, "n_obs"),
        (dict(scenario="eval", n_obs=99), ValueError, "n_obs"),
        (dict(config={"dt_s": -1}), ValueError, "config.dt_s"),
        (dict(config={"warp": 1}), ValueError, "config.warp"),
        (dict(config="fast"), TypeError, "config"),
        (dict(scenario={"start": [0, 0], "goal": [0, 1]}), ValueError, "map.obstacles"),
        (dict(seed=-1), ValueError, "seed"),
        (dict(seed=1.5), TypeError, "seed"),
        (dict(render_mode="human"), ValueError, "render_mode"),
        (dict(n_obs="six", scenario="eval"), TypeError, "n_obs"),
    ]
    for kwargs, kind, name in cases:
        with pytest.raises(kind, match=name.replace("[", r"\[")):
            artiqn.NavEnv(**kwargs)
    env = artiqn.NavEnv(scenario="eval")
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0)
    env.reset(seed=1)
    with pytest.raises(ValueError, match="action"):
        env.step(12)
    with pytest.raises(TypeError):
        env.step(1.5)
    with pytest.raises(ValueError, match="stage"):
        artiqn.NavEnv(scenario="train").reset(options={"stage": 3})
    with pytest.raises(ValueError, match="num_envs"):
        artiqn.VectorNavEnv(0)
    vec = artiqn.VectorNavEnv(3, seed=1)
    vec.reset()
    with pytest.raises(ValueError, match=r"actions\[1\]"):
        vec.step([0, 40, 0])
    with pytest.raises(ValueError, match="actions"):
        vec.step([0, 1])
