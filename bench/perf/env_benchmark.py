#!/usr/bin/python3
"""Env.step calls per second from Python against the C++ step alone (one core).

    PYTHONPATH=build/python /usr/bin/python3 bench/perf/env_benchmark.py [--scene asymmetric]
        [--steps 20000] [--mode kinematic|dynamic] [--repeats 3] [--image none|binary|bmode]

    e.g. the B-mode env: --scene soft-tissue-bmode --image bmode --steps 500

Three measures, each the best of --repeats runs of --steps steps, episodes restarted with the next
seed when they end:
  law      the closed loop: env.step(env.expert_action()) (the paper's law, eq. 55-56, computed
           in C++ and handed through Python) against the same loop inside C++;
  constant env.step(a) with a fixed small twist against the same inside C++.
The Python overhead per step is the difference of the per-step times. The exit status checks
the 10,000 steps/s target of the image-free env (--image none only).
"""
import argparse
import os
import sys
import time

import numpy as np

try:
    import usvs
except ImportError:  # run from the source tree without PYTHONPATH
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    sys.path.insert(0, os.path.join(root, "build", "python"))
    import usvs


def python_loop(env, steps, action):
    env.reset(seed=0)
    t0 = time.perf_counter()
    for _ in range(steps):
        a = env.expert_action() if action is None else action
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    return time.perf_counter() - t0


def cpp_loop(env, steps, action):
    env.reset(seed=0)
    t0 = time.perf_counter()
    env._step_repeatedly(action, steps)
    return time.perf_counter() - t0


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scene", default="asymmetric")
    parser.add_argument("--mode", default="kinematic", choices=["kinematic", "dynamic"])
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--image", default="none", choices=["none", "binary", "bmode"],
                        help="the observation's image (bmode: a sensing.source bmode scene)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="a scene override, as usvs run --set (e.g. sensing.split_check_period=25)")
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})  # one core
    overrides = {"arm.mode": args.mode}
    for item in args.set:
        key, sep, value = item.partition("=")
        if not sep:
            parser.error(f"--set {item}: expected KEY=VALUE")
        overrides[key] = value
    env = usvs.Env(args.scene, overrides=overrides, max_steps=10**7,
                   image=None if args.image == "none" else args.image)
    constant = np.array([1e-4, 0, 0, 0, 0, 1e-3])  # slow enough to stay in view over the run
    print(f"usvs {usvs.__version__}: scene {args.scene}, arm {args.mode}, image {args.image}, {args.steps} steps, "
          f"best of {args.repeats}")
    results = {}
    for name, action in (("law", None), ("constant", constant)):
        py = min(python_loop(env, args.steps, action) for _ in range(args.repeats)) / args.steps
        cpp = min(cpp_loop(env, args.steps, action) for _ in range(args.repeats)) / args.steps
        results[name] = (py, cpp)
        print(f"{name:8s}  Python Env.step: {1 / py:9.0f} steps/s ({py * 1e6:6.1f} us)   "
              f"C++ step alone: {1 / cpp:9.0f} steps/s ({cpp * 1e6:6.1f} us)   "
              f"Python overhead: {(py - cpp) * 1e6:5.1f} us/step")
    return 0 if args.image != "none" or 1 / results["law"][0] >= 10000 else 1


if __name__ == "__main__":
    sys.exit(main())
