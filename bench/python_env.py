"""Steps per second of the navigation environment from Python, beside the C++ figure measured in
the same run (`artiqn bench --only env`: one NavEnv stepping 12-obstacle worlds). Prints one
line per case and, with --json, one JSON object.

    PYTHONPATH=build/python python3 bench/python_env.py --binary build/artiqn [--json]

NavEnv.step is timed one call at a time (what a Python agent loop pays per step: the C++ step
plus the binding and Gymnasium's tuple); VectorNavEnv at 1, 64 and 1024 environments on one
thread, and at 1024 on two; all in 12-obstacle worlds like the C++ figure, and 1024 once more in
2-obstacle worlds (Table II's easy column: fewer segments per laser and clearance query).
"""
import argparse
import json
import subprocess
import time

import numpy as np

import artiqn


def cpp_steps_per_s(binary):
    out = subprocess.run([binary, "bench", "--only", "env", "--json"], check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out)["env_steps_per_s"]


def single_steps_per_s(seconds):
    env = artiqn.NavEnv(scenario="eval", n_obs=12, seed=1)
    env.reset(seed=1)
    actions = np.random.default_rng(0).integers(12, size=1 << 16).tolist()
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for a in actions[:4096]:
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()
        steps += 4096
    return steps / (time.perf_counter() - start)


def vector_steps_per_s(num_envs, threads, seconds, n_obs=12):
    env = artiqn.VectorNavEnv(num_envs, scenario="eval", n_obs=n_obs, seed=1, threads=threads)
    env.reset(seed=1)
    actions = np.random.default_rng(0).integers(12, size=(64, num_envs))
    calls, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for a in actions:
            env.step(a)
        calls += len(actions)
    return calls * num_envs / (time.perf_counter() - start)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--binary", default="build/artiqn")
    parser.add_argument("--seconds", type=float, default=2.0)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    cpp = cpp_steps_per_s(args.binary)
    single = single_steps_per_s(args.seconds)
    result = {"cpp_env_steps_per_s": cpp, "python_navenv_steps_per_s": single,
              "python_navenv_call_us": 1e6 / single,
              "python_navenv_overhead_us": 1e6 / single - 1e6 / cpp}
    for n, threads in ((1, 1), (64, 1), (1024, 1), (1024, 2)):
        result[f"python_vector_{n}x{threads}t_steps_per_s"] = vector_steps_per_s(n, threads, args.seconds)
    result["python_vector_1024x1t_nobs2_steps_per_s"] = vector_steps_per_s(1024, 1, args.seconds, 2)
    if args.json:
        print(json.dumps(result))
        return
    print(f"C++ NavEnv (baseline)        {cpp / 1e6:6.3f} M steps/s")
    print(f"Python NavEnv.step           {single / 1e6:6.3f} M steps/s  "
          f"({result['python_navenv_call_us']:.2f} us a call, "
          f"{result['python_navenv_overhead_us']:.2f} us over C++; x{single / cpp:.2f})")
    for n, threads in ((1, 1), (64, 1), (1024, 1), (1024, 2)):
        v = result[f"python_vector_{n}x{threads}t_steps_per_s"]
        print(f"Python VectorNavEnv {n:4d} x {threads}t  {v / 1e6:6.3f} M steps/s  (x{v / cpp:.2f} of C++)")
    v = result["python_vector_1024x1t_nobs2_steps_per_s"]
    print(f"Python VectorNavEnv 1024 x 1t, 2 obstacles  {v / 1e6:6.3f} M steps/s")


if __name__ == "__main__":
    main()
