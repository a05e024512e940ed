#!/usr/bin/python3
"""Tables and a plot of a usvs motion suite (bench/suites/motion.json).

    scripts/motion_table.py DIR [--plot FILE.png]

Prints one markdown row per (method, amplitude, period): trials tracked to the end, the median
over those trials of the tracking RMS and p95 (mm, deg), the feature-error RMS, and the still
probe's RMS (the motion's own size). --plot draws the median tracking RMS (mm) against the
amplitude, one line per method (Debian's matplotlib).
"""
import csv
import statistics
import sys
from collections import defaultdict


def main():
    directory = sys.argv[1]
    plot = sys.argv[sys.argv.index("--plot") + 1] if "--plot" in sys.argv else None
    rows = list(csv.DictReader(open(f"{directory}/results.csv", newline="")))
    groups = defaultdict(list)
    for r in rows:
        groups[(r["method"], float(r["object.motion.amplitude_mm"]), float(r["object.motion.period_s"]))].append(r)
    print("| method | amplitude (mm) | period (s) | tracked | RMS mm | RMS deg | p95 mm | p95 deg | feature RMS | still probe RMS mm | still probe RMS deg | failures |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    curves = defaultdict(dict)
    for (method, amp, period), rs in sorted(groups.items()):
        ok = [r for r in rs if r["outcome"] == "tracked"]
        med = lambda k: statistics.median(float(r[k]) for r in ok) if ok else float("nan")
        fails = defaultdict(int)
        for r in rs:
            if r["outcome"] != "tracked":
                fails[r["status"]] += 1
        print(f"| {method} | {amp:g} | {period:g} | {len(ok)}/{len(rs)} | {med('tracking_rms_mm'):.3f} | "
              f"{med('tracking_rms_deg'):.3f} | {med('tracking_p95_mm'):.3f} | {med('tracking_p95_deg'):.3f} | "
              f"{med('tracking_feature_rms'):.2e} | {med('still_probe_rms_mm'):.3f} | {med('still_probe_rms_deg'):.3f} | "
              f"{', '.join(f'{k} {v}' for k, v in sorted(fails.items())) or '-'} |")
        if period == 4:
            curves[method][amp] = med("tracking_rms_mm")
    if plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(6, 4))
        for method, c in sorted(curves.items()):
            a = sorted(c)
            ax.plot(a, [c[x] for x in a], marker="o", label=method)
        ax.set_xlabel("breathing amplitude, peak to peak (mm), period 4 s")
        ax.set_ylabel("tracking RMS (mm), median over trials")
        ax.grid(alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(plot, dpi=120)


if __name__ == "__main__":
    main()
