#!/usr/bin/python3
"""Plot the results of a usvs benchmark suite.

Usage: scripts/plot_bench.py DIR [--out OUTDIR] [--pdf] [--goal MM DEG]

Reads DIR/results.csv and DIR/summary.json (written by `usvs bench` or `usvs merge`) and writes
into OUTDIR (default DIR). Each trial has one outcome (the `outcome` column):
  recovered     converged in the image, L(s*) of rank 6, the final pose within tolerance;
  unobservable  converged in the image, but L(s*) has rank < 6 (e.g. 5 or 3 features, a symmetric
                object): the features cannot fix the pose by design, whatever its error;
  imprecise     converged in the image, full rank, the pose outside tolerance by a miss of precision
                (the true image off the target's, or the pose off along motions the image barely sees);
  ambiguous     converged in the image, full rank, the pose outside tolerance at another pose with
                the same true image;
  else the failure status (max_iterations, target_lost, out_of_view, ...).
A trial succeeds when it is recovered or unobservable, as in summary.json's success_rate: the pose
where the features can fix it, the image where they cannot. Files from before the outcome column
still plot (recovered if pose_recovered, ambiguous if converged, else the status).
  domain.png    the convergence domain: per scene, the success rate against the initial offset for
                each method, with Wilson 95 % intervals; curves whose trials are all unobservable
                say "(image converged: pose unobservable)" and have hollow markers, so they do not
                read as pose recovery. The rate of converged misses (ambiguous or imprecise) is dashed. With a single start level the
                trials are binned by their actual initial offset instead.
  outcomes.png  per configuration, the share of trials recovered, converged with the pose
                unobservable, imprecise, ambiguous, and failed by status.
  methods.png   (suites with sweeps) the same per scene, method and start level, pooled over the
                swept values, with the success rate and its Wilson 95 % interval.
  errors.png    distributions (empirical CDFs) of the final position and rotation errors and of
                the iterations to converge, per method (and scene when there are several). For
                unobservable trials the error is its observable part (the pose error projected onto
                the row space of L(s*): observable_position_error_mm, observable_rotation_error_deg)
                when the file has it, and the legend says "observable".
  paired.png    (suites with several methods) each trial's error under the first method against
                its error under each other method, the same trial (start, seed, sweep cell) in
                both: per scene and pair, position and rotation, log axes, the diagonal, coloured
                by which of the two succeeded, and the count of trials each side of the diagonal.
                The error is the mean over the last 25 servo iterations (position_error_mm_last25,
                rotation_error_deg_last25) when the file has it, else the final one; a tracking
                suite's is the tracking RMS (tracking_rms_mm, tracking_rms_deg). It is the full
                error, also for unobservable trials (errors.png shows their observable part).
                Errors below 0.001 are drawn at 0.001; trials that threw, or tracking trials that
                failed before their tracking window, are left out (they have no error), and so are
                scene / method pairs with no trial in common. --goal MM DEG draws a goal's lines
                and counts the trials within both.
  sensitivity.png  (files with contour_error_position_mm) per method, each trial's position error
                (mean of the last 25 iterations) against its target's sensitivity to a contour error:
                the equilibrium's RMS pose error that a 0.1 mm contour error (independent over 1 mm)
                causes there, first order (bench/loop/episode.h). One panel per scene and method,
                log axes, coloured by success, with Spearman's rank correlation. Left out: trials
                that threw, whose target's features were undefined (nan), or whose pose is
                unobservable (the sensitivity covers the observable part only).
  sweep.png     (suites with sweeps) the success rate against each swept value per method, pooled
                over the other sweep keys and the start levels, with Wilson intervals; below it
                the median final position error (observable part for unobservable trials).
--pdf also writes PDFs. Errors in the input print one line on stderr and exit with code 2.
Needs only Debian's python3-matplotlib and python3-numpy.
"""

import argparse
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
import numpy as np  # noqa: E402

Z95 = 1.959963984540054
COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf"]
STATUS_COLORS = {
    "recovered": "#2ca02c", "unobservable": "#4f8fd6", "imprecise": "#b5cf6b", "ambiguous": "#f2c14e", "max_iterations": "#8c8c8c",
    "target_lost": "#d62728", "out_of_view": "#ff7f0e", "section_split": "#9467bd", "undefined_feature": "#e377c2",
    "singular_interaction": "#7f7f7f", "diverged": "#8c564b", "joint_limit": "#637939", "unstable": "#17becf",
    "unreachable": "#bcbd22", "error": "#000000",
}
OUTCOME_LABELS = {  # legend text of outcomes.png
    "recovered": "recovered (pose within tolerance)",
    "unobservable": "converged, pose unobservable",
    "imprecise": "imprecise (converged, pose off: precision)",
    "ambiguous": "ambiguous (converged, another pose)",
}
# What a success means for a set of trials, as summary.json's success_measure: a suffix for labels.
MEASURE_NOTE = {"pose_recovered": "", "image_converged": " (image converged: pose unobservable)",
                "mixed": " (mixed: pose recovered / image converged)"}


def fail(message):
    print("plot_bench.py: " + message, file=sys.stderr)
    sys.exit(2)


def wilson(k, n, z=Z95):
    if n == 0:
        return 0.0, 1.0
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z / d * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    # The interval holds p; rounding would put p = 1's upper end a hair below it (a negative error bar).
    return min(p, max(0.0, c - h)), max(p, min(1.0, c + h))


def load(directory):
    csv_path = os.path.join(directory, "results.csv")
    summary_path = os.path.join(directory, "summary.json")
    for p in (csv_path, summary_path):
        if not os.path.isfile(p):
            fail("%s: missing (run `usvs bench SUITE --out %s` first)" % (p, directory))
    try:
        with open(summary_path) as f:
            summary = json.load(f)
    except ValueError as e:
        fail("%s: not JSON: %s" % (summary_path, e))
    rows = []
    with open(csv_path, newline="") as f:
        reader = csv.DictReader(f)
        need = ["job", "trial", "scene", "method", "level", "converged", "pose_recovered", "status",
                "iterations", "position_error_mm", "rotation_error_deg", "start_translation_mm",
                "start_rotation_deg"]
        columns = reader.fieldnames or []
        missing = [c for c in need if c not in columns]
        if missing:
            fail("%s: missing columns %s" % (csv_path, ", ".join(missing)))
        # Optional (newer files): outcome, pose_observable, and number columns: the observable part
        # of the pose error, the last-25 means, a tracking suite's RMS and its sample count.
        has_observable = "pose_observable" in columns
        optional_number_keys = [k for k in ("observable_position_error_mm", "observable_rotation_error_deg",
                                            "position_error_mm_last25", "rotation_error_deg_last25",
                                            "tracking_rms_mm", "tracking_rms_deg", "tracking_samples",
                                            "contour_error_position_mm", "contour_error_rotation_deg")
                                if k in columns]
        for n, r in enumerate(reader, start=2):
            # The seed (a 64-bit unsigned integer) stays text: it is never needed as a number.
            try:
                r["level"] = int(r["level"])
                r["trial"] = int(r["trial"])
                r["iterations"] = int(r["iterations"])
                r["converged"] = r["converged"] == "1"
                r["pose_recovered"] = r["pose_recovered"] == "1"
                for k in ("position_error_mm", "rotation_error_deg", "start_translation_mm", "start_rotation_deg"):
                    r[k] = float(r[k])
                for k in optional_number_keys:
                    r[k] = float(r[k]) if r[k] not in (None, "") else None
            except (ValueError, TypeError) as e:
                fail("%s: line %d: %s (a partial line? run `usvs bench ... --resume`)" % (csv_path, n, e))
            r["outcome"] = outcome(r)
            # Older files: no rank test, every target counts as observable (as they were plotted).
            r["pose_observable"] = r.get("pose_observable") == "1" if has_observable else True
            rows.append(r)
    if not rows:
        fail("%s: no trials yet" % csv_path)
    configurations = summary.get("configurations", [])
    for r in rows:  # the configuration of a job: job % configurations (bench/batch/suite.h)
        try:
            r["conf"] = configurations[int(r["job"]) % len(configurations)]
        except (ValueError, ZeroDivisionError, IndexError):
            fail("%s: job %s does not match %s" % (csv_path, r["job"], summary_path))
    return summary, rows


def outcome(r):
    """The trial's outcome: the `outcome` column, or for older files without it, derived as they were
    plotted (recovered, ambiguous when converged, else the status)."""
    if r.get("outcome"):
        return r["outcome"]
    if r["pose_recovered"]:
        return "recovered"
    if r["converged"]:
        return "ambiguous"
    return r["status"]


def succeeded(r):
    """Recovered, converged where the pose is unobservable, or a moving target tracked to the end
    (summary.json's success_rate)."""
    return outcome(r) in ("recovered", "unobservable", "tracked")


def success_measure(rows):
    """What the success rate of these trials measures, as summary.json's success_measure."""
    if not any(outcome(r) == "unobservable" for r in rows):
        return "pose_recovered"
    return "mixed" if any(r["pose_observable"] for r in rows) else "image_converged"


def pose_error(r, key):
    """The final pose error `key` (position_error_mm or rotation_error_deg) to plot, and whether it
    is the observable part: for unobservable trials, when the file has it."""
    if outcome(r) == "unobservable" and r.get("observable_" + key) is not None:
        return r["observable_" + key], True
    return r[key], False


def ordered(values, order):
    return [v for v in order if v in values] + sorted(v for v in values if v not in order)


def level_axis(summary):
    """x positions, tick labels and axis label for the start levels."""
    levels = summary["levels"]
    dist = summary.get("start_distribution", "")
    labels = [l["label"].replace(", ", "\n") for l in levels]
    if dist in ("sphere", "ball") and all("translation_mm" in l for l in levels):
        x = [l["translation_mm"] for l in levels]
        if all(b > a for a, b in zip(x, x[1:])):
            title = "initial offset: translation (mm), rotation (deg)"
            if dist == "ball":
                title = "initial offset: within translation (mm), rotation (deg)"
            return x, labels, title, False
    if dist == "velocity" and all("speed_mm_s" in l for l in levels):
        x = [l["speed_mm_s"] for l in levels]
        if all(b > a for a, b in zip(x, x[1:])):
            return x, labels, "move-away speed (mm/s), angular speed (deg/s)", False
    if dist == "around_scene":
        x = [l["scale"] for l in levels]
        if all(b > a for a, b in zip(x, x[1:])):
            return x, labels, "the scene's start offset, scaled by", False
    return list(range(len(levels))), labels, "start level", True


def binned_axis(rows, bins=6):
    """Quantile bins of the actual initial offset, for single-level suites: (edges, bin of each row,
    x label), or None when every row starts at the same distance."""
    t = np.array([r["start_translation_mm"] for r in rows])
    a = np.array([r["start_rotation_deg"] for r in rows])
    # Worth binning: some spread (10 % of the largest offset) and 5 trials per bin at least.
    bins = min(bins, len(rows) // 5)
    use_t = np.ptp(t) >= 0.1 * t.max() > 0
    if bins < 3 or (not use_t and not np.ptp(a) >= 0.1 * a.max() > 0):
        return None
    key = t if use_t else a
    edges = np.unique(np.quantile(key, np.linspace(0, 1, bins + 1)))
    if len(edges) < 3:
        return None
    which = np.clip(np.searchsorted(edges, key, side="right") - 1, 0, len(edges) - 2)
    return edges, which, ("initial translation (mm)" if use_t else "initial rotation (deg)") + \
        ", bins of equal counts"


def unique(seq):
    out = []
    for v in seq:
        if v not in out:
            out.append(v)
    return out


def group_label(summary, r):
    parts = [r["method"]]
    for s in summary.get("sweeps", []):
        parts.append("%s=%s" % (s["key"].split(".")[-1], sweep_text(r["conf"]["sweep"].get(s["key"]))))
    return ", ".join(parts)


def shares_starts(summary):
    """Whether pooling the sweep cells pools trials that share their starts: a sweep without
    own_trials runs every value from the same start directions."""
    return any(not s.get("own_trials", False) for s in summary.get("sweeps", []))


def plot_domain(summary, rows, out, pdf):
    scenes = ordered({r["scene"] for r in rows}, summary["scenes"])
    methods = ordered({r["method"] for r in rows}, [m["name"] for m in summary["methods"]])
    levels = summary["levels"]
    single = len(levels) == 1
    # One line per method and sweep cell; pooled per method when that would be more than 8 lines.
    by_cell = unique(group_label(summary, r) for r in sorted(rows, key=lambda r: r["conf"]["configuration"]))
    pool = len(by_cell) > 8
    label_of = (lambda r: r["method"]) if pool else (lambda r: group_label(summary, r))
    labels = methods if pool else by_cell
    panels = []
    for scene in scenes:
        srows = [r for r in rows if r["scene"] == scene]
        if single:
            b = binned_axis(srows)
            if b is None:
                continue
            edges, which, xlabel = b
            positions = list(0.5 * (edges[:-1] + edges[1:]))
            ticklabels = ["%.3g" % x for x in positions]  # bin centres (quantile bins: equal counts)
            point = {id(r): int(w) for r, w in zip(srows, which)}
        else:
            positions, ticklabels, xlabel, _ = level_axis(summary)
            point = {id(r): r["level"] for r in srows}
        panels.append((scene, srows, positions, ticklabels, xlabel, point))
    if not panels:
        return False  # every trial starts at the same distance: outcomes.png says it all
    n = len(panels)
    fig, axes = plt.subplots(1, n, figsize=(max(7.5, 5.4 * n), 4.8), squeeze=False, sharey=True)
    any_ambiguous = False
    any_unobservable = any(outcome(r) == "unobservable" for r in rows)
    # A curve's legend entry names what its success measures when that is the same in every panel;
    # else (e.g. a method over observable and unobservable scenes) the panel titles and the hollow
    # markers say it.
    measures = {}
    for scene, srows, *_ in panels:
        for label in labels:
            grow = [r for r in srows if label_of(r) == label]
            if grow:
                measures.setdefault(label, set()).add(success_measure(grow))
    for ax, (scene, srows, positions, ticklabels, xlabel, point) in zip(axes[0], panels):
        logx = min(positions) > 0 and max(positions) / min(positions) >= 8
        span = (max(positions) - min(positions)) if len(positions) > 1 else 1.0
        if logx:
            span = math.log(max(positions) / min(positions))
        per_point = set()
        for g, label in enumerate(labels):
            grow = [r for r in srows if label_of(r) == label]
            if not grow:
                continue
            xs, ps, lo, hi, amb = [], [], [], [], []
            for i, pos in enumerate(positions):
                sel = [r for r in grow if point[id(r)] == i]
                if not sel:
                    continue
                per_point.add(len(sel))
                k = sum(succeeded(r) for r in sel)
                a = sum(outcome(r) in ("ambiguous", "imprecise") for r in sel)  # converged, pose off
                w = wilson(k, len(sel))
                # Lines side by side: a small horizontal shift keeps the error bars apart.
                shift = (g - (len(labels) - 1) / 2) * 0.012 * span
                xs.append(pos * math.exp(shift) if logx else pos + shift)
                ps.append(k / len(sel))
                lo.append(k / len(sel) - w[0])
                hi.append(w[1] - k / len(sel))
                amb.append(a / len(sel))
            color = COLORS[g % len(COLORS)]
            measure = success_measure(grow)
            # Hollow markers where the success is the image only: not to be read as pose recovery.
            ax.errorbar(xs, ps, yerr=[lo, hi], color=color, marker="o", ms=5, lw=1.8, capsize=3,
                        mfc="white" if measure == "image_converged" else color)
            if any(v > 0 for v in amb):
                any_ambiguous = True
                ax.plot(xs, amb, color=color, ls="--", lw=1, marker="x", ms=4, alpha=0.8)
        if logx:
            ax.set_xscale("log")
            ax.set_xlim(min(positions) / 1.25, max(positions) * 1.25)
        ax.set_xticks(positions)
        ax.set_xticklabels(ticklabels, fontsize=8)
        ax.minorticks_off()
        ax.set_xlabel(xlabel + ("\n(log scale)" if logx else ""))
        ax.set_ylim(-0.03, 1.03)
        ax.set_yticks(np.linspace(0, 1, 6))
        ax.set_yticklabels(["%d%%" % (100 * v) for v in np.linspace(0, 1, 6)])
        ax.grid(alpha=0.3)
        note = {"image_converged": "\nsuccess = image converged (pose unobservable)",
                "mixed": "\nsuccess = pose recovered, or image converged where unobservable"}.get(
                    success_measure(srows), "")
        ax.set_title("%s (%s trials per point)%s" % (scene, "/".join(str(c) for c in sorted(per_point)), note),
                     fontsize=10)
    axes[0][0].set_ylabel("success (Wilson 95 % interval):\npose recovered, or image converged\nwhere the pose "
                          "is unobservable" if any_unobservable else "pose recovered (Wilson 95 % interval)")
    handles, names = [], []
    for g, label in enumerate(labels):  # one entry per curve (colour), filled unless image-only everywhere
        if label in measures:
            m = measures[label]
            color = COLORS[g % len(COLORS)]
            handles.append(Line2D([], [], color=color, marker="o", ms=5, lw=1.8,
                                  mfc="white" if m == {"image_converged"} else color))
            names.append(label + (MEASURE_NOTE[next(iter(m))] if len(m) == 1 else ""))
    if any(len(m) > 1 and "image_converged" in m for m in measures.values()):
        handles.append(Line2D([], [], color="0.3", marker="o", mfc="white", lw=1.8))
        names.append("hollow: image converged,\npose unobservable")
    if any_ambiguous:
        handles.append(Line2D([], [], color="0.3", ls="--", marker="x", lw=1))
        # "full rank" where the file tells rank-deficient targets apart (older files do not).
        names.append("converged,%s\npose not recovered\n(ambiguous or imprecise)"
                     % (" full rank," if any(not r["pose_observable"] for r in rows) else ""))
    axes[0][-1].legend(handles, names, fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), frameon=False)
    # Room for the legend beside the panels: about 0.065 in per character of its longest line.
    longest = max((len(line) for nm in names for line in nm.split("\n")), default=0)
    fig.set_size_inches(max(7.5, 4.4 * n + 1.2 + 0.065 * longest), 4.8)
    fig.suptitle("Convergence domain: suite %s%s" % (
        summary["suite"], "\n(sweep cells pooled: they reuse the same starts, so the intervals are optimistic)"
        if pool and shares_starts(summary) else "\n(sweep cells pooled: each value ran its own trials)"
        if pool else ""), fontsize=11)
    fig.tight_layout()
    save(fig, os.path.join(out, "domain.png"), pdf)
    return True


OUTCOME_ORDER = ["recovered", "unobservable", "imprecise", "ambiguous"]  # then the failures, by status


def outcome_categories(rows):
    return OUTCOME_ORDER + sorted({outcome(r) for r in rows} - set(OUTCOME_ORDER))


def outcome_shares(sel, cats):
    return [sum(outcome(r) == k for r in sel) / len(sel) for k in cats]


def stacked_outcome_bars(ax, y, shares, cats, **bar_options):
    """One horizontal bar per row of `shares`, split by outcome category; the share axis 0-100 %."""
    left = np.zeros(len(y))
    for j, k in enumerate(cats):
        v = np.array([s[j] for s in shares])
        if not v.any():
            continue
        ax.barh(y, v, left=left, color=STATUS_COLORS.get(k, COLORS[j % len(COLORS)]), edgecolor="white", lw=0.5,
                label=OUTCOME_LABELS.get(k, "failed: " + k.replace("_", " ")), **bar_options)
        left += v
    ax.set_xlim(0, 1)
    ax.set_xticks(np.linspace(0, 1, 6))
    ax.set_xticklabels(["%d%%" % (100 * v) for v in np.linspace(0, 1, 6)])
    ax.grid(axis="x", alpha=0.3)


def plot_outcomes(summary, rows, out, pdf):
    configurations = summary["configurations"]
    cats = outcome_categories(rows)
    labels, shares, counts = [], [], []
    for c in configurations:
        if c["trials"] == 0:
            continue
        sel = [r for r in rows if r["conf"]["configuration"] == c["configuration"]]
        if not sel:
            continue
        parts = [c["scene"], c["method"]]
        if len(summary["levels"]) > 1:
            parts.append(c["level_label"])
        parts += ["%s=%s" % (k.split(".")[-1], sweep_text(v)) for k, v in c["sweep"].items()]
        labels.append(" | ".join(parts))
        shares.append(outcome_shares(sel, cats))
        counts.append(len(sel))
    if not labels:
        return
    h = max(2.6, 0.26 * len(labels) + 1.3)
    fig, ax = plt.subplots(figsize=(11, h))
    y = np.arange(len(labels))[::-1]
    stacked_outcome_bars(ax, y, shares, cats)
    ax.set_yticks(y)
    ax.set_yticklabels(["%s  (n=%d)" % (l, n) for l, n in zip(labels, counts)], fontsize=7.5)
    ax.set_xlabel("share of trials")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    ax.set_title("Outcomes per configuration: suite %s" % summary["suite"], fontsize=11)
    fig.tight_layout()
    save(fig, os.path.join(out, "outcomes.png"), pdf)


def plot_methods(summary, rows, out, pdf):
    """Per scene, method and start level, pooled over the sweeps: the outcome shares and the
    success rate with its Wilson 95 % interval (the README's method tables, drawn). Only for suites
    with sweeps, where outcomes.png has one bar per swept value."""
    if not summary.get("sweeps") or any(outcome(r) == "tracked" for r in rows):
        return  # no sweeps: outcomes.png is per method already; tracking suites: scripts/motion_table.py
    cats = outcome_categories(rows)
    groups = {}
    for c in summary["configurations"]:
        key = (c["scene"], c["method"], c["level_label"] if len(summary["levels"]) > 1 else "")
        groups.setdefault(key, set()).add(c["configuration"])
    labels, shares, successes = [], [], []
    for key, confs in groups.items():
        sel = [r for r in rows if r["conf"]["configuration"] in confs]
        if not sel:
            continue
        k = sum(succeeded(r) for r in sel)
        lo, hi = wilson(k, len(sel))
        labels.append("%s  (n=%d)" % (" | ".join(x for x in key if x), len(sel)))
        shares.append(outcome_shares(sel, cats))
        successes.append((k / len(sel), lo, hi))
    if not labels:
        return
    fig, ax = plt.subplots(figsize=(10, max(3.2, 0.42 * len(labels) + 2.4)))
    y = np.arange(len(labels))[::-1]
    stacked_outcome_bars(ax, y, shares, cats, height=0.7)
    for yi, (p, lo, hi) in zip(y, successes):
        ax.errorbar([p], [yi], xerr=[[p - lo], [hi - p]], fmt="|", color="black", capsize=4, lw=1.2)
        ax.text(1.01, yi, "%.0f %% [%.0f, %.0f]" % (100 * p, 100 * lo, 100 * hi), va="center", fontsize=8)
    ax.set_yticks(y)
    ax.set_yticklabels(labels, fontsize=8.5)
    ax.set_xlabel("share of trials (black: success rate, Wilson 95 % interval)")
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.12 - 0.9 / len(labels)), ncol=3, frameon=False)
    ax.set_title("Outcomes per method, pooled over the sweeps: suite %s" % summary["suite"], fontsize=11)
    fig.tight_layout()
    save(fig, os.path.join(out, "methods.png"), pdf)


def sweep_text(v):
    return v if isinstance(v, str) else json.dumps(v, separators=(",", ":"))


def ecdf(ax, values, color, label, ls="-"):
    v = np.sort(np.asarray(values, dtype=float))
    if len(v) == 0:
        return
    y = np.arange(0, len(v) + 1) / len(v)
    ax.step(np.concatenate([[v[0]], v]), y, where="post", color=color, lw=1.6, ls=ls, label=label)


def plot_errors(summary, rows, out, pdf):
    scenes = ordered({r["scene"] for r in rows}, summary["scenes"])
    methods = ordered({r["method"] for r in rows}, [m["name"] for m in summary["methods"]])
    series = [(s, m) for s in scenes for m in methods if any(r["scene"] == s and r["method"] == m for r in rows)]
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.3))
    styles = ["-", "--", ":", "-."]
    any_observable_part = False
    for i, (scene, method) in enumerate(series):
        sel = [r for r in rows if r["scene"] == scene and r["method"] == method]
        if len(scenes) > 1 and len(methods) > 1:
            color, ls = COLORS[scenes.index(scene) % len(COLORS)], styles[methods.index(method) % len(styles)]
        else:
            color, ls = COLORS[i % len(COLORS)], "-"
        label = "%s / %s" % (scene, method) if len(scenes) > 1 and len(methods) > 1 else (
            scene if len(scenes) > 1 else method)
        # Unobservable trials: the observable part of the error (the rest the features cannot see).
        position = [pose_error(r, "position_error_mm") for r in sel]
        rotation = [pose_error(r, "rotation_error_deg") for r in sel]
        k = sum(o for _, o in position)
        any_observable_part = any_observable_part or k > 0
        label += " (n=%d%s)" % (len(sel), "" if k == 0 else ", observable error" if k == len(sel) else
                                ", observable error for %d unobservable" % k)
        floor = 1e-5
        ecdf(axes[0], [max(e, floor) for e, _ in position], color, label, ls)
        ecdf(axes[1], [max(e, floor) for e, _ in rotation], color, label, ls)
        ecdf(axes[2], [r["iterations"] for r in sel if r["converged"]], color, label, ls)
    for ax, xlabel in zip(axes[:2], ["final position error (mm)", "final rotation error (deg)"]):
        if any_observable_part:
            xlabel += "\n(unobservable trials: the observable part)"
        ax.set_xscale("log")
        ax.axvline(1.0, color="k", lw=0.8, ls=":")
        ax.text(1.0, 0.02, " 1 (default\n success)", fontsize=7, va="bottom")
        ax.set_xlabel(xlabel)
    axes[2].set_xlabel("servo iterations to converge (converged trials)")
    for ax in axes:
        ax.set_ylim(0, 1.02)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("fraction of trials")
    axes[2].set_ylabel("fraction of converged trials")
    axes[0].legend(fontsize=7.5, loc="upper left")
    fig.suptitle("Final pose errors and convergence times: suite %s (all start levels and sweep cells pooled)"
                 % summary["suite"], fontsize=11)
    fig.tight_layout()
    save(fig, os.path.join(out, "errors.png"), pdf)


def as_number(text):
    try:
        return float(text)
    except ValueError:
        return None


def plot_sweeps(summary, rows, out, pdf):
    sweeps = summary.get("sweeps", [])
    if not sweeps:
        return False
    methods = ordered({r["method"] for r in rows}, [m["name"] for m in summary["methods"]])
    scenes = ordered({r["scene"] for r in rows}, summary["scenes"])
    fig, axes = plt.subplots(2, len(sweeps), figsize=(max(7.5, 5.2 * len(sweeps) + 0.6), 6.6), squeeze=False,
                             sharex="col", gridspec_kw={"height_ratios": [3, 2]})
    any_observable_part = False
    for col, sweep in enumerate(sweeps):
        key = sweep["key"]
        values = [sweep_text(v) for v in sweep["values"]]
        numbers = [as_number(v) for v in values]
        numeric = all(n is not None for n in numbers)
        positions = numbers if numeric else list(range(len(values)))
        logx = numeric and min(numbers) > 0 and max(numbers) / min(numbers) >= 20
        top, bottom = axes[0][col], axes[1][col]
        g = 0
        for scene in scenes:
            for method in methods:
                sel = [r for r in rows if r["scene"] == scene and r["method"] == method]
                if not sel:
                    continue
                xs, ps, lo, hi, med = [], [], [], [], []
                for v, pos in zip(sweep["values"], positions):
                    cell = [r for r in sel if r["conf"]["sweep"].get(key) == v]
                    if not cell:
                        continue
                    k = sum(succeeded(r) for r in cell)
                    w = wilson(k, len(cell))
                    xs.append(pos)
                    ps.append(k / len(cell))
                    lo.append(k / len(cell) - w[0])
                    hi.append(w[1] - k / len(cell))
                    errors = [pose_error(r, "position_error_mm") for r in cell]
                    any_observable_part = any_observable_part or any(o for _, o in errors)
                    med.append(max(float(np.median([e for e, _ in errors])), 1e-5))
                label = method if len(scenes) == 1 else "%s / %s" % (scene, method)
                measure = success_measure(sel)
                color = COLORS[g % len(COLORS)]
                top.errorbar(xs, ps, yerr=[lo, hi], color=color, marker="o", ms=5, lw=1.6, capsize=3,
                             mfc="white" if measure == "image_converged" else color,
                             label=label + MEASURE_NOTE[measure])
                bottom.plot(xs, med, color=color, marker="o", ms=4, lw=1.4)
                g += 1
        top.set_ylim(-0.03, 1.03)
        top.set_yticks(np.linspace(0, 1, 6))
        top.set_yticklabels(["%d%%" % (100 * v) for v in np.linspace(0, 1, 6)])
        top.set_title(key, fontsize=10)
        top.grid(alpha=0.3)
        bottom.set_yscale("log")
        bottom.axhline(1.0, color="k", lw=0.8, ls=":")
        bottom.grid(alpha=0.3)
        bottom.set_xlabel(key)
        if logx:
            for ax in (top, bottom):
                ax.set_xscale("log")
        bottom.set_xticks(positions)
        bottom.set_xticklabels(values, fontsize=8, rotation=30 if max(len(v) for v in values) > 6 else 0)
        bottom.minorticks_off()
    any_unobservable = any(outcome(r) == "unobservable" for r in rows)
    axes[0][0].set_ylabel("success (Wilson 95 % interval):\npose recovered, or image\nconverged where unobservable"
                          if any_unobservable else "pose recovered\n(Wilson 95 % interval)")
    axes[1][0].set_ylabel("median final\nposition error (mm)" + (
        "\n(unobservable trials:\nthe observable part)" if any_observable_part else ""))
    axes[0][0].legend(fontsize=8, loc="lower left")
    pooled = len(summary["levels"]) > 1 or (len(sweeps) > 1 and shares_starts(summary))
    fig.suptitle("Sweeps: suite %s%s" % (summary["suite"], "\n(each point pools the other sweep keys and the start "
                                         "levels;\nthey reuse the same starts, so the intervals are optimistic)"
                                         if pooled else ""), fontsize=11)
    fig.tight_layout()
    save(fig, os.path.join(out, "sweep.png"), pdf)
    return True


PAIR_COLORS = {(True, True): ("#2ca02c", "both succeed"), (False, True): ("#1f77b4", "only the second"),
               (True, False): ("#ff7f0e", "only the first"), (False, False): ("#d62728", "neither")}


def plot_paired(summary, rows, out, pdf, goal=None):
    """paired.png: per scene, the first method's error against each other method's, trial by trial."""
    methods = ordered({r["method"] for r in rows}, [m["name"] for m in summary["methods"]])
    if len(methods) < 2:
        return False
    scenes = ordered({r["scene"] for r in rows}, summary["scenes"])
    # A moving target's error is its tracking RMS; a still one's the mean of its last 25 iterations
    # (older files: the final error).
    tracking = all(r.get("tracking_rms_mm") is not None for r in rows)
    last25 = all(r.get("position_error_mm_last25") is not None for r in rows)
    keys = (("tracking_rms_mm", "tracking_rms_deg") if tracking else
            ("position_error_mm_last25", "rotation_error_deg_last25") if last25 else
            ("position_error_mm", "rotation_error_deg"))
    measure = ("RMS over the tracking window" if tracking else "mean of the last 25 iterations" if last25
               else "final")
    # The same trial under two methods: same scene, trial, start level and sweep cell.
    def cell(r):
        return (r["scene"], r["trial"], r["level"], json.dumps(r["conf"].get("sweep", {}), sort_keys=True))
    # A trial without an error to show is left out, not drawn as a perfect one: one that threw
    # (status error: every column 0), or a tracking trial that failed before its tracking window.
    def has_error(r):
        return r["status"] != "error" and (not tracking or (r.get("tracking_samples") or 0) > 0)
    by_method = {m: {cell(r): r for r in rows if r["method"] == m and has_error(r)} for m in methods}
    pairs = []  # (scene, first method, second method, the trials both have)
    for scene in scenes:
        for second in methods[1:]:
            common = [c for c in by_method[methods[0]] if c[0] == scene and c in by_method[second]]
            if common:
                pairs.append((scene, methods[0], second, common))
    if not pairs:
        return False
    fig, axes = plt.subplots(len(pairs), 2, figsize=(10, 4.6 * len(pairs)), squeeze=False)
    floor = 1e-3
    for row_axes, (scene, first, second, common) in zip(axes, pairs):
        ok = [(succeeded(by_method[first][c]), succeeded(by_method[second][c])) for c in common]
        if goal:  # the goal holds for both errors at once
            within = [sum(r[keys[0]] <= goal[0] and r[keys[1]] <= goal[1] for r in (by_method[m][c] for c in common))
                      for m in (first, second)]
        for ax, key, unit, goal_value in zip(row_axes, keys, ("mm", "deg"), goal or (None, None)):
            xs = np.array([max(by_method[first][c][key], floor) for c in common])
            ys = np.array([max(by_method[second][c][key], floor) for c in common])
            for combination, (color, label) in PAIR_COLORS.items():
                sel = [i for i, o in enumerate(ok) if o == combination]
                if sel:
                    ax.scatter(xs[sel], ys[sel], s=22, color=color, alpha=0.85, edgecolor="none",
                               label="%s (%d)" % (label, len(sel)))
            lo, hi = min(xs.min(), ys.min()) / 1.5, max(xs.max(), ys.max()) * 1.5
            ax.plot([lo, hi], [lo, hi], color="k", lw=0.8)
            ax.set_xlim(lo, hi)
            ax.set_ylim(lo, hi)
            text = "%s smaller: %d; %s smaller: %d" % (second, int(np.sum(ys < xs)), first, int(np.sum(xs < ys)))
            if goal_value is not None:
                ax.axvline(goal_value, color="k", lw=0.8, ls=":")
                ax.axhline(goal_value, color="k", lw=0.8, ls=":")
                text += "\nwithin %g mm and %g deg: %d (%s), %d (%s)" % (goal[0], goal[1], within[0], first,
                                                                       within[1], second)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_aspect("equal")
            ax.grid(alpha=0.3, which="both")
            what = "position" if unit == "mm" else "rotation"
            ax.set_xlabel("%s error (%s), %s" % (what, unit, first))
            ax.set_ylabel("%s error (%s), %s" % (what, unit, second))
            # The counts above the panel, not inside it: top left is where "only the first
            # succeeds" falls.
            ax.set_title("%s: %d paired trials\n%s" % (scene, len(common), text), fontsize=8)
        row_axes[0].legend(fontsize=7, loc="lower right", title="success", title_fontsize=7)
    fig.suptitle("Paired trials: suite %s (pose error, %s; below the diagonal the second method ends nearer)"
                 % (summary["suite"], measure), fontsize=10)
    fig.tight_layout()
    save(fig, os.path.join(out, "paired.png"), pdf)
    return True


def spearman(xs, ys):
    """Spearman's rank correlation (ties ranked by order: the errors are continuous); needs 3 or more pairs."""
    rx = np.argsort(np.argsort(xs))
    ry = np.argsort(np.argsort(ys))
    return float(np.corrcoef(rx, ry)[0, 1])


def plot_sensitivity(summary, rows, out, pdf):
    """sensitivity.png: per method, the trial's pose error against its target's contour-error sensitivity."""
    key = "contour_error_position_mm"
    usable = [r for r in rows if r.get(key) is not None and math.isfinite(r[key]) and r[key] > 0
              and r["status"] != "error" and r["pose_observable"]]
    if not usable:
        return False
    error_key = "position_error_mm_last25" if all(r.get("position_error_mm_last25") is not None for r in usable) \
        else "position_error_mm"
    methods = ordered({r["method"] for r in usable}, [m["name"] for m in summary["methods"]])
    scenes = ordered({r["scene"] for r in usable}, summary["scenes"])
    panels = [(scene, method) for scene in scenes for method in methods
              if any(r["scene"] == scene and r["method"] == method for r in usable)]
    columns = min(4, len(panels))
    lines = (len(panels) + columns - 1) // columns
    fig, axes = plt.subplots(lines, columns, figsize=(max(3.6 * columns, 7.5), 3.4 * lines + 0.4), squeeze=False)
    floor = 1e-3
    xs_all = np.array([r[key] for r in usable])
    ys_all = np.array([max(r[error_key], floor) for r in usable])
    lo, hi = min(xs_all.min(), ys_all.min()) / 1.5, max(xs_all.max(), ys_all.max()) * 1.5
    for ax, (scene, method) in zip(axes.flat, panels):
        sel = [r for r in usable if r["scene"] == scene and r["method"] == method]
        xs = np.array([r[key] for r in sel])
        ys = np.array([max(r[error_key], floor) for r in sel])
        good = np.array([succeeded(r) for r in sel])
        if good.any():
            ax.scatter(xs[good], ys[good], s=20, color="#2ca02c", edgecolor="none", alpha=0.85, label="success")
        if (~good).any():
            ax.scatter(xs[~good], ys[~good], s=20, color="#d62728", edgecolor="none", alpha=0.85, label="failure")
        ax.plot([lo, hi], [lo, hi], color="k", lw=0.8, ls=":")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlim(lo, hi)
        ax.set_ylim(lo, hi)
        ax.grid(alpha=0.3, which="both")
        name = method if len(scenes) == 1 else "%s, %s" % (scene, method)
        rank = ", Spearman %.2f" % spearman(xs, ys) if len(sel) > 2 else ""
        ax.set_title("%s (%d trial%s%s)" % (name, len(sel), "" if len(sel) == 1 else "s", rank), fontsize=8.5)
        ax.set_xlabel("target's sensitivity: mm per 0.1 mm of contour error", fontsize=7.5)
        ax.set_ylabel("position error (mm), %s" % ("last 25" if error_key.endswith("last25") else "final"),
                      fontsize=7.5)
        ax.tick_params(labelsize=7)
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    # Both classes in the legend whatever the first panel holds (proxies, not that panel's points).
    handles = [Line2D([], [], ls="", marker="o", ms=5, color=c, alpha=0.85, label=l)
               for c, l in (("#2ca02c", "success"), ("#d62728", "failure"))]
    axes.flat[0].legend(handles=handles, fontsize=7, loc="upper left")
    fig.suptitle("Suite %s: pose error against the target's sensitivity to contour error\n(dotted: equal)"
                 % summary["suite"], fontsize=10)
    fig.tight_layout()
    save(fig, os.path.join(out, "sensitivity.png"), pdf)
    return True


def save(fig, path, pdf):
    fig.savefig(path, dpi=130)
    if pdf:
        fig.savefig(os.path.splitext(path)[0] + ".pdf")
    plt.close(fig)
    print("wrote " + path)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("dir", help="a usvs bench (or merge) output directory")
    parser.add_argument("--out", help="where to write the PNGs (default DIR)")
    parser.add_argument("--pdf", action="store_true", help="also write PDFs")
    parser.add_argument("--goal", nargs=2, type=float, metavar=("MM", "DEG"),
                        help="paired.png: draw this position and rotation goal and count the trials within it")
    args = parser.parse_args()
    if args.goal and not all(v > 0 for v in args.goal):
        fail("--goal %g %g: expected two positive numbers (mm, deg)" % tuple(args.goal))
    if not os.path.isdir(args.dir):
        fail("%s: not a directory" % args.dir)
    summary, rows = load(args.dir)
    out = args.out or args.dir
    os.makedirs(out, exist_ok=True)
    plot_domain(summary, rows, out, args.pdf)
    plot_outcomes(summary, rows, out, args.pdf)
    plot_methods(summary, rows, out, args.pdf)
    plot_errors(summary, rows, out, args.pdf)
    plot_sweeps(summary, rows, out, args.pdf)
    plot_paired(summary, rows, out, args.pdf, args.goal)
    plot_sensitivity(summary, rows, out, args.pdf)
    if not summary.get("complete", True):
        print("note: the run is incomplete (%s of %s jobs)" % (summary.get("jobs_done"), summary.get("jobs_expected")))


if __name__ == "__main__":
    main()
