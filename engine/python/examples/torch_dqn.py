"""A small DQN in PyTorch against artiqn.VectorNavEnv: 64 environments stepped in C++, one
replay buffer, a target network, epsilon-greedy exploration. Not run by the test suite (PyTorch
is not a Debian package here); it shows how a Python agent plugs into the paper's world.

    pip install torch   # where PyPI is reachable
    PYTHONPATH=build/python python3 engine/python/examples/torch_dqn.py --frames 200000
"""
import argparse

import numpy as np
import torch
from torch import nn

import artiqn


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--frames", type=int, default=200_000)
    parser.add_argument("--envs", type=int, default=64)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    envs = artiqn.VectorNavEnv(args.envs, preset="paper", scenario="train", seed=args.seed)
    obs_scale = torch.as_tensor(envs.single_observation_space.high)

    def net():
        return nn.Sequential(nn.Linear(artiqn.OBS_DIM, 128), nn.ReLU(), nn.Linear(128, 128),
                             nn.ReLU(), nn.Linear(128, artiqn.NUM_ACTIONS))

    q, target = net(), net()
    target.load_state_dict(q.state_dict())
    opt = torch.optim.Adam(q.parameters(), lr=3e-4)
    capacity, batch, gamma = 100_000, 256, 0.99
    buf_o = np.zeros((capacity, artiqn.OBS_DIM), np.float32)
    buf_a = np.zeros(capacity, np.int64)
    buf_r = np.zeros(capacity, np.float32)
    buf_o2 = np.zeros_like(buf_o)
    buf_d = np.zeros(capacity, np.float32)
    size = head = 0

    obs, _ = envs.reset(seed=args.seed)
    just_reset = np.zeros(args.envs, bool)  # next-step autoreset: these rows are not transitions
    returns, episode_return, outcomes = [], np.zeros(args.envs), []
    for step in range(args.frames // args.envs):
        eps = max(0.05, 1.0 - step * args.envs / (0.3 * args.frames))
        with torch.no_grad():
            greedy = q(torch.as_tensor(obs) / obs_scale).argmax(1).numpy()
        actions = np.where(rng.random(args.envs) < eps, rng.integers(12, size=args.envs), greedy)
        obs2, rewards, terminated, truncated, infos = envs.step(actions)
        keep = ~just_reset
        n = int(keep.sum())
        idx = (head + np.arange(n)) % capacity
        buf_o[idx], buf_a[idx], buf_r[idx] = obs[keep], actions[keep], rewards[keep]
        buf_o2[idx], buf_d[idx] = obs2[keep], terminated[keep]  # a timeout still bootstraps
        head, size = (head + n) % capacity, min(capacity, size + n)
        episode_return += np.where(keep, rewards, 0)
        ended = terminated | truncated
        for i in np.flatnonzero(ended):
            returns.append(episode_return[i])
            outcomes.append(artiqn.OUTCOMES[infos["outcome"][i]])
            episode_return[i] = 0
        just_reset = ended
        obs = obs2
        if size >= 10_000:
            j = rng.integers(size, size=batch)
            o, o2 = torch.as_tensor(buf_o[j]) / obs_scale, torch.as_tensor(buf_o2[j]) / obs_scale
            with torch.no_grad():
                y = torch.as_tensor(buf_r[j]) + gamma * (1 - torch.as_tensor(buf_d[j])) * target(o2).max(1).values
            pred = q(o).gather(1, torch.as_tensor(buf_a[j])[:, None]).squeeze(1)
            loss = nn.functional.smooth_l1_loss(pred, y)
            opt.zero_grad()
            loss.backward()
            opt.step()
        if step % 250 == 0:
            target.load_state_dict(q.state_dict())
            recent = outcomes[-200:]
            if recent:
                print(f"frames {step * args.envs:8d}  eps {eps:.2f}  return {np.mean(returns[-200:]):7.2f}  "
                      f"success {np.mean([o == 'goal' for o in recent]):.2f}")


if __name__ == "__main__":
    main()
