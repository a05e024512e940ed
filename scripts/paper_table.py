#!/usr/bin/python3
"""The README's side-by-side table: the paper's scenarios A-E, each with the exact (model-based)
interaction matrix, with the model-free estimate, and with the paper's estimator as written
(no depth gate, no batch prior), through `usvs run`.

Usage: scripts/paper_table.py [--usvs build/usvs] [--out out/paper-table] [--seed N]
Prints a Markdown table; every episode's trace and summary stay under --out.
"""
import argparse
import json
import os
import subprocess
import sys

# The model-free variant of a teleported-start scene: the paper's protocol of section VI (move
# away at constant velocity for 100 images, learn on the last 60, then servo).
LEARN = ["servo.normals=estimated", "servo.interaction=current", "sensing.contour=polar",
         "start.mode=velocity", "start.velocity=[0.0005,-0.0005,0.001,0.01,-0.01,0.005]",
         "start.iterations=100"]
# The paper's estimator as written: no depth gate, no prior in the batch fit (usvs's two
# additions, on by default in every model-free scene, both off).
PAPER_LITERAL = ["estimator.min_depth_step=0", "estimator.batch_prior=false"]
SCENARIOS = [
    ("A", "ellipsoid", [], LEARN),
    ("B", "cylinder", [], LEARN),
    ("C", "asymmetric-model-free", ["servo.normals=mesh"], []),
    ("D", "sphere", ["servo.normals=mesh"], []),
    ("E", "soft-tissue", ["servo.normals=mesh"], []),
]


def run(usvs, scene, overrides, out, seed):
    cmd = [usvs, "run", scene, "--out", out, "--seed", str(seed)]
    for o in overrides:
        cmd += ["--set", o]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode not in (0, 3):
        sys.exit(f"paper_table.py: {' '.join(cmd)} failed: {done.stderr.strip()}")
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f)


def main():
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--usvs", default=os.path.join(here, "build", "usvs"))
    p.add_argument("--out", default="out/paper-table")
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    if not os.access(a.usvs, os.X_OK):
        sys.exit(f"paper_table.py: {a.usvs}: no usvs executable (run scripts/setup.sh first)")
    print("| scenario | scene | features | L | outcome | iterations | position error (mm) | rotation error (deg) | "
          "final observable position error (mm) | final observable rotation error (deg) | normal error median (deg) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for letter, scene, model_based, model_free in SCENARIOS:
        for label, overrides in (("model-based", model_based), ("model-free", model_free),
                                 ("model-free, paper-literal", model_free + PAPER_LITERAL)):
            s = run(a.usvs, scene, overrides, os.path.join(a.out, f"{scene}-{label}"), a.seed)
            features = s["config"]["servo"]["features"].replace(",", " ")
            normal = f"{s['normal_error_median_deg']:.2f}" if label.startswith("model-free") else "-"
            outcome = s.get("outcome", "?")
            if outcome == "unobservable":
                outcome = f"converged, pose unobservable (rank {s['interaction_rank_at_target']})"
            elif outcome == "failed":
                outcome = f"failed: {s['status']}"
            print(f"| {letter} | {scene} | {features} | {label} | {outcome} | {s['iterations']} | "
                  f"{s['position_error_mm_last25']:.4f} | {s['rotation_error_deg_last25']:.4f} | "
                  f"{s['observable_position_error_mm']:.4f} | {s['observable_rotation_error_deg']:.4f} | {normal} |")


if __name__ == "__main__":
    main()
