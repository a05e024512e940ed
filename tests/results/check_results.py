#!/usr/bin/python3
"""The headline figures the docs state, rerun and checked (ctest -L results).

Each claim runs `usvs run SCENE --seed K` for its seeds (in parallel, one process per core) and
counts the episodes whose pose error, the mean over the last 25 servo images, is within a bound:

  soft-tissue-bmode, seeds 0-9 (scenes/README.md, sim/imaging/README.md "In short"): all 10 within
  the paper's gelatin result (0.75 mm, 1.06 deg), at least 8 within the stretch goal (0.3 mm, 0.5 deg).
  the intensity-based law on anatomy-bmode's organ in fat, one plane, from 1 mm and about 1 deg,
  seeds 0-5 (six drawn targets; bench/suites/README.md "Moments or intensities": 20 of 20 from
  1 mm, 1 deg, median 0.013 mm): all 6 recovered (1 mm, 1 deg), at least 5 within 0.15 mm, 0.15 deg.
  the intensity-based law on both planes of anatomy-bmode's biplane probe (anatomy-bmode-intensity)
  from the scene's start, seeds 0-3 (sim/imaging/README.md "Organs in tissue": 20 of 20, median 0.004 mm): all 4
  recovered, at least 3 within 0.05 mm, 0.05 deg.
  the anatomy scene (its biplane probe) on long bones (200 mm) and on limbed shapes (100 mm), organ
  and episode seeds 0-9 (bench/suites/README.md "usvs bench anatomy": 91 % of bones and 81 % of
  limbed shapes recovered): at least 8 of 10 of each recovered (1 mm, 1 deg).
  the project's model-free servo (anatomy-model-free: the biplane probe, normals from the
  move-away's surface points, its own move-away start), on lobed organs (60 mm), limbed shapes
  (100 mm) and long bones (200 mm), organ and episode seeds 0-9 (bench/suites/README.md "usvs bench
  anatomy": 100 % of lobed organs, 88 % of limbed shapes and 92 % of bones recovered; 10, 9 and 10
  of these 10 within the bounds): at least 9, 8 and 8 of 10 recovered (1 mm, 1 deg).

A claim that no longer holds fails the test with the seeds' errors, so a change that moves a
documented figure says so instead of leaving the docs wrong.

  tests/results/check_results.py BUILD_DIR [--jobs N]
"""
import argparse
import concurrent.futures
import json
import os
import subprocess
import sys
import tempfile

CLAIMS = [
    {
        "scene": "soft-tissue-bmode",
        "seeds": range(10),
        "bounds": [  # (position mm, rotation deg, at least this many of the seeds)
            (0.75, 1.06, 10),
            (0.3, 0.5, 8),
        ],
    },
    {
        "scene": "anatomy-bmode",
        "overrides": ["probe.planes=single", "servo.law=intensity", "servo.interaction=desired",
                      "start.offset=[0.0006,-0.0006,0.0005,0.01,0.008,-0.008]"],
        "seeds": range(6),
        "bounds": [(1.0, 1.0, 6), (0.15, 0.15, 5)],
    },
    {
        "scene": "anatomy-bmode-intensity",
        "overrides": [],
        "seeds": range(4),
        "bounds": [(1.0, 1.0, 4), (0.05, 0.05, 3)],
    },
    {
        "scene": "anatomy",
        "overrides": ["object.organ.family=bone", "object.organ.size_mm=200"],
        "organ_seed": True,
        "seeds": range(10),
        "bounds": [(1.0, 1.0, 8)],
    },
    {
        "scene": "anatomy",
        "overrides": ["object.organ.family=limbed", "object.organ.size_mm=100"],
        "organ_seed": True,
        "seeds": range(10),
        "bounds": [(1.0, 1.0, 8)],
    },
    {
        "scene": "anatomy-model-free",
        "overrides": ["object.organ.family=lobed", "object.organ.size_mm=60"],
        "organ_seed": True,
        "seeds": range(10),
        "bounds": [(1.0, 1.0, 9)],
    },
    {
        "scene": "anatomy-model-free",
        "overrides": ["object.organ.family=limbed", "object.organ.size_mm=100"],
        "organ_seed": True,
        "seeds": range(10),
        "bounds": [(1.0, 1.0, 8)],
    },
    {
        "scene": "anatomy-model-free",
        "overrides": ["object.organ.family=bone", "object.organ.size_mm=200"],
        "organ_seed": True,
        "seeds": range(10),
        "bounds": [(1.0, 1.0, 8)],
    },
]


def run_one(usvs, index, claim, seed, out_dir):
    scene = claim["scene"]
    out = os.path.join(out_dir, f"claim{index}-{scene}-{seed}")
    overrides = claim.get("overrides", []) + ([f"object.organ.seed={seed}"] if claim.get("organ_seed") else [])
    sets = [arg for override in overrides for arg in ("--set", override)]
    done = subprocess.run([usvs, "run", scene, "--seed", str(seed), "--out", out] + sets,
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if done.returncode not in (0, 3):
        raise RuntimeError(f"usvs run {scene} --seed {seed}: exit {done.returncode}: {done.stderr.strip()}")
    with open(os.path.join(out, "summary.json")) as f:
        s = json.load(f)
    return seed, s["status"], s["position_error_mm_last25"], s["rotation_error_deg_last25"]


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("build_dir")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    usvs = os.path.join(args.build_dir, "usvs")
    failed = False
    with tempfile.TemporaryDirectory(prefix="usvs-results-") as out_dir:
        for index, claim in enumerate(CLAIMS):
            with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
                rows = sorted(pool.map(lambda k: run_one(usvs, index, claim, k, out_dir), claim["seeds"]))
            name = " ".join([claim["scene"]] + claim.get("overrides", []))
            for seed, status, mm, deg in rows:
                print(f"{name} seed {seed}: {status}, {mm:.3f} mm, {deg:.3f} deg (last 25 images)")
            for mm_bound, deg_bound, at_least in claim["bounds"]:
                within = sum(1 for _, _, mm, deg in rows if mm <= mm_bound and deg <= deg_bound)
                ok = within >= at_least
                failed |= not ok
                print(f"{'ok' if ok else 'FAILED'}: {within} of {len(rows)} within {mm_bound} mm and {deg_bound} deg "
                      f"(the docs say at least {at_least})")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
