#!/usr/bin/python3
"""Steps per second of datnav.Env.step from Python against the same loop in C++
(bench_env_cpp), and of VectorEnv(B, workers) against one Env.

usage: PYTHONPATH=build/python python3 python/bench/bench_env.py \
           --cpp build/python/bench_env_cpp --scene SCENE --cache CACHE/SCENE \
           [--size 128] [--steps 2000] [--vector 8] [--workers 8]

Each loop steps random actions without Done (the C++ loop's sequence) and
resets to the same start after 100 steps. Prints one JSON object.
"""
import argparse
import json
import subprocess
import time

import numpy as np

import datnav


def python_loop(path, size, render, steps, start, target):
    env = datnav.Env(path, size=size, render=render, device="cpu", max_steps=100)
    env.reset(start=start, target=target)
    actions = [datnav.keyed_random(1, "bench", i) % 5 for i in range(steps)]
    t0 = time.perf_counter()
    n = 0
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        n += 1
        if terminated or truncated:
            env.reset(start=start, target=target)
    seconds = time.perf_counter() - t0
    env.close()
    return steps / seconds


def cpp_loop(binary, path, size, render, steps, start, target):
    out = subprocess.run([binary, path, str(size), "1" if render else "0", str(steps), start,
                          target], check=True, capture_output=True, text=True).stdout
    return json.loads(out)["steps_per_s"]


def single_random_loop(path, size, render, steps):
    """One Env doing what each VectorEnv slot does: random starts (reset()),
    random actions without Done, 100-step episodes."""
    env = datnav.Env(path, size=size, render=render, device="cpu", max_steps=100)
    env.reset()
    actions = [datnav.keyed_random(0, "bench", t) % 5 for t in range(steps)]
    t0 = time.perf_counter()
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        if terminated or truncated:
            env.reset()
    seconds = time.perf_counter() - t0
    env.close()
    return steps / seconds


def vector_loop(path, envs, workers, size, steps, render):
    venv = datnav.VectorEnv([path] * envs, workers=workers, size=size, render=render,
                            max_steps=100)
    venv.reset()
    rounds = max(1, steps // envs)
    actions = [np.array([datnav.keyed_random(b, "bench", t) % 5 for b in range(envs)])
               for t in range(rounds)]
    t0 = time.perf_counter()
    for a in actions:
        venv.step(a)
    seconds = time.perf_counter() - t0
    venv.close()
    return rounds * envs / seconds


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--cpp", required=True)
    p.add_argument("--scene", required=True)
    p.add_argument("--cache", required=True)
    p.add_argument("--size", type=int, default=128)
    p.add_argument("--cache-size", type=int, default=0, help="the cache's render size")
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--vector", type=int, default=8)
    p.add_argument("--workers", type=int, default=8)
    p.add_argument("--target", default="")
    p.add_argument("--repeat", type=int, default=3)
    args = p.parse_args()
    env = datnav.Env(args.cache, size=args.cache_size or args.size, render=False)
    obs, info = env.reset()
    start, target = info["state"], args.target or info["target_name"]
    env.close()
    result = {"start": start, "target": target}
    # Best of --repeat runs, Python and C++ interleaved (the machine is shared).
    for name, path, render, size, steps in [
            ("cache_no_render", args.cache, False, args.cache_size or args.size, args.steps * 50),
            ("cache_render_%d" % (args.cache_size or args.size), args.cache, True,
             args.cache_size or args.size, args.steps * 5),
            ("live_no_render", args.scene, False, args.size, args.steps * 5),
            ("live_render_%d" % args.size, args.scene, True, args.size, args.steps)]:
        py = cpp = 0
        for _ in range(args.repeat):
            py = max(py, python_loop(path, size, render, steps, start, target))
            cpp = max(cpp, cpp_loop(args.cpp, path, size, render, steps, start, target))
        result[name] = {"python_steps_per_s": round(py, 1), "cpp_steps_per_s": round(cpp, 1),
                        "python_overhead_percent": round(100 * (cpp / py - 1), 1)}
    size = args.cache_size or args.size
    for render, steps in [(False, args.steps * 50), (True, args.steps * 5)]:
        single = max(single_random_loop(args.cache, size, render, steps)
                     for _ in range(args.repeat))
        row = {"one_env_steps_per_s": round(single, 1)}
        for workers in sorted({1, args.workers}):
            many = max(vector_loop(args.cache, args.vector, workers, size, steps, render)
                       for _ in range(args.repeat))
            row["vector%d_workers%d_steps_per_s" % (args.vector, workers)] = round(many, 1)
            row["speedup_workers%d" % workers] = round(many / single, 2)
        result["vector_cache_" + ("render" if render else "no_render")] = row
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
