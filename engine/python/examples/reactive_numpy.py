"""A hand-written policy in plain numpy against artiqn.NavEnv: head for the goal along the axis
that closes most of the distance, and turn along the freest perpendicular when the laser ahead
reads too close. No learning; it shows the loop and the observation's layout.

    PYTHONPATH=build/python python3 engine/python/examples/reactive_numpy.py --episodes 50
"""
import argparse

import numpy as np

import artiqn

DIRECTIONS = np.array([[1, 0], [0, 1], [-1, 0], [0, -1]])  # actions 3d..3d+2: +x, +y, -x, -y
CLOSE_M = 0.45


def act(obs, goal):
    px, py, lasers = obs[0], obs[1], obs[3:]
    to_goal = np.asarray(goal) - (px, py)
    # Directions ranked by how much of the way to the goal they cover.
    ranked = np.argsort(-(DIRECTIONS @ to_goal))
    for d in ranked:
        if lasers[d] > CLOSE_M:
            speed = 2 if lasers[d] > 1.0 and np.abs(to_goal).max() > 0.5 else 0
            return 3 * d + speed
    return 3 * int(np.argmax(lasers))  # boxed in: the freest way, slowly


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--n-obs", type=int, default=2)
    args = parser.parse_args()
    env = artiqn.NavEnv(scenario="eval", n_obs=args.n_obs, seed=0)
    outcomes = []
    for episode in range(args.episodes):
        obs, info = env.reset(seed=episode)
        goal = env.world["goal"]
        done = False
        while not done:
            obs, reward, terminated, truncated, info = env.step(act(obs, goal))
            done = terminated or truncated
        outcomes.append(info["outcome"])
        print(f"episode {episode}: {info['outcome']} after {info['steps']} steps")
    print(f"success rate {np.mean([o == 'goal' for o in outcomes]):.2f}")


if __name__ == "__main__":
    main()
