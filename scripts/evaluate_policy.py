#!/usr/bin/python3
"""Scores a learned policy against the scene's moment law on the same trials.

    PYTHONPATH=build/python /usr/bin/python3 scripts/evaluate_policy.py out/policy/anatomy.pt
        [--scene anatomy-single-plane] [--set KEY=VALUE]... [--organ-seeds 0-19] [--trials 5] [--seed 17]
        [--out out/policy/eval]

Each trial is one organ (object.organ.seed), one target drawn by the scene's rule and one start,
all fixed by the env's episode seed; both methods run that same trial in usvs.Env, the law through
Env.expert_action() (which reproduces `usvs run` bit for bit) and the policy on the observation.
Every trial is scored by the episode itself (Env.episode_summary(): the outcome of summary.json),
so `recovered` means here what it means in `usvs bench`; the success rate counts `recovered` and
`unobservable` as usvs bench's does. Writes OUT/results.csv (one row per
trial and method, the columns named as usvs bench's results.csv) and OUT/summary.json (per
method: trials, outcomes, success rate with its Wilson 95 % interval; paired: the exact McNemar
test of the two methods on the same trials), and prints the table.
"""
import argparse
import csv
import json
import math
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plot_bench  # noqa: E402  (its Wilson interval: one for the scripts)

COLUMNS = ["job", "trial", "seed", "scene", "method", "object.organ.seed", "converged", "pose_recovered",
           "pose_observable", "outcome", "status", "reason", "iterations", "position_error_mm", "rotation_error_deg",
           "true_image_error", "linear_image_error"]


def wilson(k, n):
    """plot_bench's Wilson 95 % interval; undefined (NaN) without trials."""
    return (float("nan"), float("nan")) if n == 0 else plot_bench.wilson(k, n)


def mcnemar_exact(b, c):
    """Two-sided exact McNemar p-value: b trials only the first method recovers, c only the second."""
    n = b + c
    if n == 0:
        return 1.0
    tail = sum(math.comb(n, k) for k in range(0, min(b, c) + 1)) / 2 ** n
    return min(1.0, 2 * tail)


def seed_range(text):
    lo, _, hi = text.partition("-")
    return list(range(int(lo), int(hi or lo) + 1))


def run_trial(env, seed, act):
    obs, _ = env.reset(seed=seed)
    done = False
    while not done:
        obs, _, terminated, truncated, _ = env.step(act(env, obs))
        done = terminated or truncated
    return env.episode_summary()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("policy", help="a file written by scripts/train_policy.py")
    ap.add_argument("--scene", default=None, help="default: the scene the policy was trained on")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="scene overrides")
    ap.add_argument("--organ-seeds", default="0-19", help="organ seeds, e.g. 0-19 (default)")
    ap.add_argument("--trials", type=int, default=5, help="trials per organ (default 5)")
    ap.add_argument("--seed", type=int, default=17, help="the trials' base seed (default 17)")
    ap.add_argument("--out", default="out/policy/eval")
    args = ap.parse_args()
    try:
        import train_policy  # PyTorch, for the policy file
        import usvs
    except ImportError as e:
        print(f"evaluate_policy.py: {e}: run with /usr/bin/python3 after `apt install python3-torch python3-numpy`, "
              "with PYTHONPATH=build/python", file=sys.stderr)
        sys.exit(2)

    policy, meta = train_policy.load(args.policy)
    scene = args.scene or meta["scene"]
    overrides = dict(meta.get("overrides", {}))
    overrides.update(dict(kv.split("=", 1) for kv in args.set))
    organs = seed_range(args.organ_seeds)
    for what, key in (("training", "organ_seeds"), ("validation", "validation_organ_seeds")):
        seen = meta.get(key)
        if seen and any(seen[0] <= o <= seen[1] for o in organs):
            print(f"evaluate_policy.py: --organ-seeds {args.organ_seeds} overlaps the {what} organs "
                  f"{seen[0]}-{seen[1]}", file=sys.stderr)
            sys.exit(2)
    methods = {"law": lambda env, obs: env.expert_action(),
               "learned": lambda env, obs: policy.twist(obs[None, :])[0]}
    os.makedirs(args.out, exist_ok=True)
    rows, job = [], 0
    started = time.time()
    total = len(organs) * args.trials
    for i, organ in enumerate(organs):
        o = dict(overrides)
        o["object.organ.seed"] = str(organ)
        env = usvs.Env(scene, overrides=o)
        for t in range(args.trials):
            seed = args.seed * 1000000 + organ * 1000 + t  # the env draws target and start from it
            for method, act in methods.items():
                s = run_trial(env, seed, act)
                row = {"job": job, "trial": i * args.trials + t, "seed": seed, "scene": scene, "method": method,
                       "object.organ.seed": organ}
                row.update({k: s.get(k) for k in COLUMNS if k not in row})
                rows.append(row)
                job += 1
        done = (i + 1) * args.trials
        print(f"\revaluate_policy: {done}/{total} trials, {time.time() - started:.0f} s", end="", file=sys.stderr,
              flush=True)
    print(file=sys.stderr)
    with open(os.path.join(args.out, "results.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(rows)

    summary = {"policy": os.path.abspath(args.policy), "scene": scene, "overrides": overrides,
               "organ_seeds": [organs[0], organs[-1]], "trials_per_organ": args.trials, "seed": args.seed,
               "trained": meta, "methods": {}}
    by = {m: {r["trial"]: r for r in rows if r["method"] == m} for m in methods}
    for m in methods:
        rs = list(by[m].values())
        k = sum(r["outcome"] in ("recovered", "unobservable") for r in rs)  # usvs bench's success
        outcomes = {}
        for r in rs:
            word = r["outcome"] if r["outcome"] != "failed" else r["status"]
            outcomes[word] = outcomes.get(word, 0) + 1
        errs = sorted(r["position_error_mm"] for r in rs)
        summary["methods"][m] = {"trials": len(rs), "recovered": sum(r["outcome"] == "recovered" for r in rs),
                                 "successes": k, "success_rate": k / len(rs) if rs else None,
                                 "success_wilson95": wilson(k, len(rs)), "outcomes": outcomes,
                                 "median_position_error_mm": errs[len(errs) // 2] if errs else None}
    def success(r):
        return r["outcome"] in ("recovered", "unobservable")
    b = sum(success(by["law"][t]) and not success(by["learned"][t]) for t in by["law"])
    c = sum(not success(by["law"][t]) and success(by["learned"][t]) for t in by["law"])
    summary["paired"] = {"method_a": "law", "method_b": "learned", "only_a": b, "only_b": c,
                         "mcnemar_exact_p": mcnemar_exact(b, c)}
    with open(os.path.join(args.out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=2)
    print(f"{scene}, organ seeds {organs[0]}-{organs[-1]} x {args.trials} trials (the same trials for both):")
    for m, s in summary["methods"].items():
        lo, hi = s["success_wilson95"]
        top = ", ".join(f"{v} {k}" for k, v in sorted(s["outcomes"].items(), key=lambda kv: -kv[1]))
        print(f"  {m:8s} success {s['successes']:3d}/{s['trials']}  {100 * s['success_rate']:5.1f} % "
              f"[{100 * lo:4.1f}, {100 * hi:5.1f}]  median error {s['median_position_error_mm']:.2f} mm  ({top})")
    p = summary["paired"]
    print(f"  paired: {p['only_a']} trials only the law succeeds, {p['only_b']} only the policy; "
          f"exact McNemar p = {p['mcnemar_exact_p']:.3g}")
    print(f"wrote {args.out}/results.csv and {args.out}/summary.json")


if __name__ == "__main__":
    main()
