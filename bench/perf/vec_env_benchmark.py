#!/usr/bin/python3
"""usvs.VecEnv throughput: steps per second over all envs, the scene's law through Python.

    PYTHONPATH=build/python /usr/bin/python3 bench/perf/vec_env_benchmark.py [--scene asymmetric]
        [--envs 64] [--threads 1 2] [--steps 300] [--image none|binary|bmode]

Each thread count: best of three runs of --steps vectorised steps (autoreset included), after one
warm-up step; the scene's arm is kinematic. The issue's goals: >= 90k steps/s on 2 cores without
images (64 envs), >= 1.8x one thread; >= 600 steps/s with B-mode images.
"""
import argparse
import os
import sys
import time

try:
    import usvs
except ImportError:
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    sys.path.insert(0, os.path.join(root, "build", "python"))
    import usvs


def measure(scene, envs, threads, steps, image):
    env = usvs.VecEnv(scene, num_envs=envs, threads=threads, overrides={"arm.mode": "kinematic"},
                      image=None if image == "none" else image)
    env.reset(seed=0)
    env.step(env.expert_actions())
    best = 0.0
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(steps):
            env.step(env.expert_actions())
        best = max(best, steps * envs / (time.perf_counter() - t0))
    return best


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scene", default="asymmetric")
    p.add_argument("--envs", type=int, default=64)
    p.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    p.add_argument("--steps", type=int, default=300)
    p.add_argument("--image", default="none", choices=["none", "binary", "bmode"])
    a = p.parse_args()
    print(f"usvs {usvs.__version__}: scene {a.scene}, {a.envs} envs, image {a.image}, {a.steps} steps, best of 3")
    first = None
    for t in a.threads:
        rate = measure(a.scene, a.envs, t, a.steps, a.image)
        first = first or rate
        print(f"threads {t}: {rate:10.0f} steps/s   ({rate / first:.2f}x the first)")


if __name__ == "__main__":
    main()
