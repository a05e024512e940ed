#!/usr/bin/python3
"""Draw simulated B-mode frames of a mesh (linear and convex arrays) beside its binary section.

Usage: scripts/bmode_figure.py [--usvs build/usvs] [--mesh meshes/kidney.stl]
                               [--pose 'tx ty tz rx ry rz'] [--seed N] [--out FILE.png]

Runs `usvs slice --mesh M --pose P --png binary.png --bmode bmode.png --bmode-seed N` (and again
with `--bmode-array convex`) in a temporary directory and draws the three images side by side on
the probe's field of view (mm, x across the probe, depth down); the convex panel outlines its
sector (60 deg from a centre of curvature 50 mm above the face), black in water. The default pose is the soft-tissue-bmode scene's target: a
section of the bundled kidney about 4.7 cm deep. Errors (usvs missing or failing, unreadable
images) print one line on stderr and exit with code 2. Needs only Debian's python3-matplotlib.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TARGET_POSE = "-0.0168698 0.0099284 0.0453808 -0.205326 1.91144 -2.053254"


def fail(message):
    print(f"bmode_figure.py: {message}", file=sys.stderr)
    sys.exit(2)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--usvs", default=os.path.join(ROOT, "build", "usvs"))
    ap.add_argument("--mesh", default=os.path.join(ROOT, "meshes", "kidney.stl"))
    ap.add_argument("--pose", default=TARGET_POSE)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default=os.path.join(ROOT, "scripts", "figures", "bmode_kidney.png"))
    args = ap.parse_args()
    if not os.access(args.usvs, os.X_OK):
        fail(f"{args.usvs}: not an executable (build the usvs target, or pass --usvs)")

    with tempfile.TemporaryDirectory() as tmp:
        binary, bmode, convex = (os.path.join(tmp, f) for f in ("binary.png", "bmode.png", "convex.png"))
        runs = []
        for extra in (["--png", binary, "--bmode", bmode], ["--bmode", convex, "--bmode-array", "convex"]):
            cmd = [args.usvs, "slice", "--mesh", args.mesh, "--pose", args.pose, "--bmode-seed", str(args.seed)] + extra
            run = subprocess.run(cmd, capture_output=True, text=True)
            if run.returncode != 0:
                fail(f"{' '.join(cmd)} exited with {run.returncode}: {run.stderr.strip()}")
            runs.append(run)
        try:
            section = json.loads(runs[0].stdout)
            images = [mpimg.imread(bmode), mpimg.imread(convex), mpimg.imread(binary)]
        except (ValueError, OSError) as e:
            fail(f"unreadable usvs slice output: {e}")

    rows, cols = images[0].shape[:2]
    # The probe's field of view [mm]: the images carry the default 0.3 mm pixels.
    pixel_mm = 0.3
    width, depth = cols * pixel_mm, rows * pixel_mm
    extent = (-0.5 * width, 0.5 * width, depth, 0)
    fig, axes = plt.subplots(1, 3, figsize=(9.0, 4.6), sharey=True)
    titles = ["B-mode, linear array (3.5 MHz, 3 mm slice)", "B-mode, convex array", "binary section (the geometry)"]
    for ax, image, title in zip(axes, images, titles):
        ax.imshow(image, cmap="gray", vmin=0, vmax=1, extent=extent, interpolation="bilinear")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("x (mm)", fontsize=8)
        ax.tick_params(labelsize=7)
    axes[0].set_ylabel("depth (mm)", fontsize=8)
    # The convex sector's outline: arcs at the face and the deepest sample, and the outer beams.
    import numpy as np  # noqa: E402  (Debian's python3-numpy, a matplotlib dependency)
    radius, half = 50.0, np.radians(30)
    t = np.linspace(-half, half, 100)
    for rho in (radius, radius + depth):
        axes[1].plot(rho * np.sin(t), rho * np.cos(t) - radius, color="#4a90d9", lw=0.7, ls="--")
    for side in (-half, half):
        rho = np.array([radius, radius + depth])
        axes[1].plot(rho * np.sin(side), rho * np.cos(side) - radius, color="#4a90d9", lw=0.7, ls="--")
    axes[1].set_xlim(extent[0], extent[1])
    axes[1].set_ylim(extent[2], extent[3])
    area_cm2 = 1e4 * section["area"]
    name = os.path.basename(args.mesh)
    where = "at the soft-tissue-bmode target" if args.pose == TARGET_POSE else f"at pose {args.pose}"
    fig.suptitle(f"{name}: section of {area_cm2:.2f} cm$^2$ {where} (seed {args.seed})", fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out, dpi=130, bbox_inches="tight")
    print(args.out)


if __name__ == "__main__":
    main()
