#!/usr/bin/python3
"""Tables and a plot of a usvs motion suite (bench/suites/motion.json, motion-model-free.json).

    scripts/motion_table.py DIR [--plot FILE.png] [--at KEY=VALUE ...]

Prints one markdown row per method and swept motion setting (every results.csv column named
object.motion.*: amplitude, period, rotation, ...): trials tracked to the end, the median over
those trials of the tracking RMS and p95 (mm, deg), the feature-error RMS, and the still probe's
RMS (the motion's own size). --plot draws the median tracking RMS (mm) against the amplitude, one
line per method, the other swept keys held at their most common value, period 4 s, or as given by
--at (e.g. --at rotation_deg=3) (Debian's matplotlib).
"""
import csv
import statistics
import sys
from collections import Counter, defaultdict


def short(key):
    return key.replace("object.motion.", "")


def main():
    directory = sys.argv[1]
    plot = sys.argv[sys.argv.index("--plot") + 1] if "--plot" in sys.argv else None
    rows = list(csv.DictReader(open(f"{directory}/results.csv", newline="")))
    if not rows:
        sys.exit(f"{directory}/results.csv: no rows")
    keys = [k for k in rows[0] if k.startswith("object.motion.")]
    groups = defaultdict(list)
    for r in rows:
        groups[(r["method"],) + tuple(float(r[k]) for k in keys)].append(r)
    print("| method | " + " | ".join(short(k) for k in keys) +
          " | tracked | RMS mm | RMS deg | p95 mm | p95 deg | feature RMS | still probe RMS mm | still probe RMS deg | failures |")
    print("|---|" + "---|" * len(keys) + "---|---|---|---|---|---|---|---|---|")
    # The plot's curves: amplitude on x, the other keys held at their most common value (period 4 s).
    amplitude = "object.motion.amplitude_mm"
    others = [k for k in keys if k != amplitude]
    held = {k: Counter(float(r[k]) for r in rows).most_common(1)[0][0] for k in others}
    if "object.motion.period_s" in held and any(float(r["object.motion.period_s"]) == 4 for r in rows):
        held["object.motion.period_s"] = 4.0
    for i, a in enumerate(sys.argv):
        if a == "--at" and i + 1 < len(sys.argv):
            key, _, value = sys.argv[i + 1].partition("=")
            try:
                number = float(value)
            except ValueError:
                number = None
            if "object.motion." + key not in held or number is None:
                sys.exit(f"motion_table.py: --at {sys.argv[i + 1]}: expected KEY=NUMBER with KEY one of " +
                         ", ".join(short(k) for k in others))
            held["object.motion." + key] = number
    curves = defaultdict(dict)
    for group, rs in sorted(groups.items()):
        method, values = group[0], dict(zip(keys, group[1:]))
        ok = [r for r in rs if r["outcome"] == "tracked"]
        med = lambda k: statistics.median(float(r[k]) for r in ok) if ok else float("nan")
        fails = Counter(r["status"] for r in rs if r["outcome"] != "tracked")
        print(f"| {method} | " + " | ".join(f"{values[k]:g}" for k in keys) +
              f" | {len(ok)}/{len(rs)} | {med('tracking_rms_mm'):.3f} | "
              f"{med('tracking_rms_deg'):.3f} | {med('tracking_p95_mm'):.3f} | {med('tracking_p95_deg'):.3f} | "
              f"{med('tracking_feature_rms'):.2e} | {med('still_probe_rms_mm'):.3f} | {med('still_probe_rms_deg'):.3f} | "
              f"{', '.join(f'{k} {v}' for k, v in sorted(fails.items())) or '-'} |")
        if amplitude in values and all(values[k] == v for k, v in held.items()):
            curves[method][values[amplitude]] = med("tracking_rms_mm")
    if plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(6, 4))
        for method, c in sorted(curves.items()):
            a = sorted(x for x in c if c[x] == c[x])
            lost = sorted(x for x in c if c[x] != c[x])  # no trial tracked to the end
            label = method + (f" (no trial tracked at {', '.join(f'{x:g}' for x in lost)} mm)" if lost else "")
            ax.plot(a, [c[x] for x in a], marker="o", label=label)
        held_text = ", ".join(f"{short(k)} {v:g}" for k, v in held.items())
        ax.set_xlabel("breathing amplitude, peak to peak (mm)" + (f"; {held_text}" if held_text else ""))
        ax.set_ylabel("tracking RMS (mm), median over trials")
        ax.set_yscale("log")
        ax.grid(alpha=0.3, which="both")
        ax.legend()
        fig.tight_layout()
        fig.savefig(plot, dpi=120)


if __name__ == "__main__":
    main()
