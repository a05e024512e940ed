#!/usr/bin/python3
"""Plot one usvs servoing episode in the style of the paper's figures.

Usage: scripts/plot_trace.py DIR [--out FILE.png] [--pdf]

Reads DIR/trace.csv and DIR/summary.json (written by `usvs run`) and draws, in one figure
(default DIR/episode.png):
  (a) the driving features' errors: |e_k| normalized by its value at the start of the servo
      phase (log scale), and the raw errors in readable units (linear);
  (b) the commanded probe twist, translational (mm/s) and rotational (deg/s), with the achieved
      twist dashed;
  (c) the 3-D probe trajectory in the object frame (mm), with start, end and target marked;
  (d) the pose error (mm, deg; log scale).
The move-away phase, if any, is shaded. --pdf also writes the figure as a PDF next to the PNG.
Errors in the input (missing directory, file, column or key, unreadable value) print one line on
stderr and exit with code 2. Needs only Debian's python3-matplotlib and python3-numpy.
"""

import argparse
import csv
import json
import math
import os
import sys
import textwrap

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

FEATURES = ["xg", "yg", "alpha", "sqrt_a", "phi1", "phi2"]
# servo.orientation eccentricity_vector (servo/features.h): ecc_cos and ecc_sin take the slots of
# alpha and phi1, and their colours.
ECCENTRICITY_VECTOR = {"ecc_cos": "alpha", "ecc_sin": "phi1"}
# Label, factor from the trace's SI value to the plotted unit, unit.
FEATURE_STYLE = {
    "xg": (r"$x_g$", 1e3, "mm"),
    "yg": (r"$y_g$", 1e3, "mm"),
    "alpha": (r"$\alpha$", 180.0 / math.pi, "deg"),
    "sqrt_a": (r"$\sqrt{a}$", 1e3, "mm"),
    "phi1": (r"$\phi_1$", 1.0, "–"),
    "phi2": (r"$\phi_2$", 1.0, "–"),
    "ecc_cos": (r"$e \cos 2\alpha$", 1.0, "–"),
    "ecc_sin": (r"$e \sin 2\alpha$", 1.0, "–"),
}
FEATURE_COLOR = dict(zip(FEATURES, ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b"]))
FEATURE_COLOR.update({name: FEATURE_COLOR[slot] for name, slot in ECCENTRICITY_VECTOR.items()})
AXIS_COLOR = ["#1f77b4", "#ff7f0e", "#2ca02c"]
TWIST = ["vx", "vy", "vz", "wx", "wy", "wz"]
BEFORE_SERVO_COLOR = "#e8e8e8"
# Extra style of the time series: dots too when the trace is so short a line would hardly show.
POINTS = {}


class InputError(Exception):
    """A problem with the episode's files: reported on one line, exit code 2."""


# ----------------------------------------------------------------------------------------------
# Input


def read_trace(path):
    """Returns (columns: dict name -> np.array of float, phases: np.array of str)."""
    try:
        with open(path, newline="") as f:
            reader = csv.reader(f)
            try:
                header = next(reader)
            except StopIteration:
                raise InputError(f"{path}: empty file (no header row)")
            header = [h.strip() for h in header]
            rows = [r for r in reader if r]
    except OSError as e:
        raise InputError(f"{path}: cannot read ({e.strerror})")
    index = {name: i for i, name in enumerate(header)}
    for needed in ("iteration", "phase", "time"):
        if needed not in index:
            raise InputError(f"{path}: missing column '{needed}'")
    for n, r in enumerate(rows, start=2):
        if len(r) != len(header):
            raise InputError(f"{path}: line {n} has {len(r)} fields, the header has {len(header)}")
    phases = np.array([r[index["phase"]].strip() for r in rows], dtype=object)
    columns = {}
    for name, i in index.items():
        if name == "phase":
            continue
        values = np.empty(len(rows))
        for n, r in enumerate(rows):
            try:
                values[n] = float(r[i])
            except ValueError:
                raise InputError(f"{path}: line {n + 2}, column '{name}': not a number: {r[i]!r}")
        columns[name] = values
    return columns, phases


def require_columns(path, columns, names):
    for name in names:
        if name not in columns:
            raise InputError(f"{path}: missing column '{name}'")


def read_summary(path):
    try:
        with open(path) as f:
            summary = json.load(f)
    except OSError as e:
        raise InputError(f"{path}: cannot read ({e.strerror})")
    except json.JSONDecodeError as e:
        raise InputError(f"{path}: not valid JSON ({e.msg} at line {e.lineno})")
    if not isinstance(summary, dict):
        raise InputError(f"{path}: not a JSON object")
    return summary


def summary_key(path, summary, dotted, default=KeyError):
    node = summary
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            if default is KeyError:
                raise InputError(f"{path}: missing key '{dotted}'")
            return default
        node = node[part]
    return node


# ----------------------------------------------------------------------------------------------
# Drawing helpers


def fmt(x):
    """A compact number for titles: 3 significant digits, scientific when tiny."""
    if x is None or not isinstance(x, (int, float)) or not math.isfinite(x):
        return "n/a"
    if x != 0 and abs(x) < 1e-3:
        return f"{x:.1e}"
    return f"{x:.3g}"


def darker(color, f=0.6):
    r, g, b = matplotlib.colors.to_rgb(color)
    return (r * f, g * f, b * f)


def shade_before_servo(ax, span):
    if span is not None:
        ax.axvspan(span[0], span[1], color=BEFORE_SERVO_COLOR, zorder=0, lw=0)


def positive(v):
    """Values <= 0 (or not finite) cannot be drawn on a log axis: hide them."""
    v = np.abs(np.asarray(v, dtype=float))
    return np.where(np.isfinite(v) & (v > 0), v, np.nan)


def no_data(ax, text="no rows to draw"):
    ax.set_xlim(0, 1)
    ax.tick_params(axis="both", which="both", left=False, labelleft=False, bottom=False, labelbottom=False)
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", color="0.45",
            fontsize=12, style="italic")


def finish_time_axis(ax, time, xlabel=True):
    if len(time) == 1:
        ax.set_xlim(time[0] - 0.02, time[0] + 0.02)
    elif len(time) > 1:
        ax.set_xlim(time[0], time[-1])
    if xlabel:
        ax.set_xlabel("time [s]")
    ax.grid(True, which="major", color="0.85", lw=0.8)
    ax.grid(True, which="minor", color="0.93", lw=0.5)


def legend(ax, handles=None, span=None, **kw):
    """A legend that also explains the move-away shading when there is one."""
    if handles is None:
        handles, _ = ax.get_legend_handles_labels()
    handles = list(handles)
    if span is not None:
        handles.append(Patch(facecolor=BEFORE_SERVO_COLOR, edgecolor="0.7", label=span[2]))
    if handles:
        kw.setdefault("fontsize", 9)
        kw.setdefault("framealpha", 0.9)
        ax.legend(handles=handles, **kw)


# ----------------------------------------------------------------------------------------------
# Panels


def log_floor(ax, series, keep, also=()):
    """Bottom of a log axis: a little below the smallest value of the rows in `keep` (the servo
    rows), so the numerically-zero error at the very start of a move-away does not squash the rest."""
    values = [positive(v)[keep] for v in series if len(v)]
    values = np.concatenate(values) if values else np.array([])
    values = values[np.isfinite(values)]
    if values.size:
        bottom = values.min() * 0.3
        for level in also:  # reference lines that must stay in view
            if level is not None and level > 0:
                bottom = min(bottom, level * 0.5)
        ax.set_ylim(bottom=bottom)


FEATURE_DASH = ["-", (0, (6, 2)), (0, (2, 1.5)), (0, (6, 2, 2, 2)), (0, (1, 1)), (0, (9, 3))]


def panel_feature_errors(ax_log, ax_lin, t, cols, features, servo, span, gain):
    ax_log.set_title("(a) feature errors", loc="left", fontweight="bold")
    ax_log.set_yscale("log")
    ax_lin.set_ylabel("error $e_k = s_k - s_k^*$  [mm | deg | –]")
    for ax in (ax_log, ax_lin):
        shade_before_servo(ax, span)
    ax_lin.axhline(0, color="0.4", lw=0.8)
    if len(t) == 0:
        no_data(ax_log)
        no_data(ax_lin)
    # Normalize by the error at the start of servoing; with no servo row, by each error's maximum.
    has_servo = bool(servo.any())
    start = int(np.argmax(servo)) if has_servo else 0
    ax_log.set_ylabel(r"$|e_k(t)\,/\,e_k(t_0)|$,  $t_0$ = servo start" if has_servo
                      else r"$|e_k(t)|\,/\,\max_t |e_k|$  (no servo phase)")
    normalized = []
    for n, f in enumerate(features):
        label, scale, unit = FEATURE_STYLE[f]
        color = FEATURE_COLOR[f]
        e = cols["e_" + f]
        finite = np.abs(e[np.isfinite(e)])
        peak = finite.max() if finite.size and finite.max() > 0 else 1.0
        ref, note = peak, ""
        if has_servo:
            ref = abs(e[start])
            if not (math.isfinite(ref) and ref > 0):
                ref, note = peak, " (÷ max: zero at $t_0$)"
        # Decreasing widths and distinct dashes keep curves that coincide (decoupled decay) visible.
        lw = 2.6 - 0.3 * n
        y = positive(e / ref) if len(e) else e
        normalized.append(y)
        ax_log.plot(t, y, color=color, lw=lw, ls=FEATURE_DASH[n % len(FEATURE_DASH)], label=label + note, **POINTS)
        ax_lin.plot(t, e * scale, color=color, lw=1.6, label=f"{label} [{unit}]", **POINTS)
    if has_servo and isinstance(gain, (int, float)) and gain > 0:
        ts = t[servo]
        ax_log.plot(ts, np.exp(-gain * (ts - ts[0])), color="k", lw=0.9, ls=":", zorder=5,
                    label=r"$e^{-\lambda (t - t_0)}$")
    if has_servo:
        log_floor(ax_log, normalized, servo)
    finish_time_axis(ax_log, t, xlabel=False)
    finish_time_axis(ax_lin, t)
    legend(ax_log, span=span, loc="lower left", ncol=2)
    legend(ax_lin, loc="best", ncol=2)


def panel_velocity(ax_v, ax_w, t, cols, span):
    ax_v.set_title("(b) probe velocity (probe frame)", loc="left", fontweight="bold")
    ax_v.set_ylabel("translational [mm/s]")
    ax_w.set_ylabel("rotational [deg/s]")
    for ax, names, scale, sym in ((ax_v, TWIST[:3], 1e3, "v"), (ax_w, TWIST[3:], 180.0 / math.pi, r"\omega")):
        shade_before_servo(ax, span)
        ax.axhline(0, color="0.4", lw=0.8)
        handles = []
        for color, name in zip(AXIS_COLOR, names):
            axis = name[1]
            (h,) = ax.plot(t, cols["vc_" + name] * scale, color=color, lw=1.6, label=f"${sym}_{axis}$", **POINTS)
            ax.plot(t, cols["va_" + name] * scale, color=darker(color), lw=0.9, ls="--", zorder=3)
            handles.append(h)
        handles.append(plt.Line2D([], [], color="0.3", lw=1.6, label="commanded"))
        handles.append(plt.Line2D([], [], color="0.3", lw=0.9, ls="--", label="achieved"))
        if len(t) == 0:
            no_data(ax)
        finish_time_axis(ax, t, xlabel=ax is ax_w)
        legend(ax, handles=handles, span=span if ax is ax_v else None, loc="best", ncol=2)


def equal_3d_limits(ax, points):
    """Cube limits around the points: the same scale on x, y and z (at least a 1 mm box)."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = (lo + hi) / 2
    half = max((hi - lo).max() / 2 * 1.08, 0.5)
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre):
        setter(c - half, c + half)
    try:
        ax.set_box_aspect((1, 1, 1), zoom=1.0)
    except TypeError:  # matplotlib < 3.6
        ax.set_box_aspect((1, 1, 1))
    return centre[2] - half


def panel_trajectory(ax, cols, phases, target_mm):
    ax.set_title("(c) probe trajectory (object frame)", loc="left", fontweight="bold")
    ax.computed_zorder = False  # draw in the zorder given here, so the markers stay on top
    p = np.column_stack([cols["pose_tx"], cols["pose_ty"], cols["pose_tz"]]) * 1e3
    pts = np.vstack([p, target_mm[None, :]]) if len(p) else target_mm[None, :]
    floor = equal_3d_limits(ax, pts)
    away = phases == "move_away"
    approach = phases == "approach"
    servo = phases == "servo"
    handles = []
    # The servo path often retraces the move-away one: draw the move-away thin and dashed on top.
    for mask, style in ((servo, dict(color="#1f77b4", lw=2.4, label="servo")),
                        (approach, dict(color="#2ca02c", lw=1.6, ls=":", label="planned move (model search)")),
                        (away, dict(color="0.25", lw=1.2, ls="--", label="move away"))):
        if mask.any():
            q = p[mask]
            # Shadow on the floor for depth, then the path.
            ax.plot(q[:, 0], q[:, 1], np.full(len(q), floor), color="0.78", lw=1.0, ls=style.get("ls", "-"),
                    zorder=1)
            (h,) = ax.plot(q[:, 0], q[:, 1], q[:, 2], zorder=3 if mask is away else 2, **style)
            handles.append(h)
    marker = dict(depthshade=False, edgecolor="k", linewidth=0.8)
    handles.append(ax.scatter(*target_mm, s=320, marker="*", color="gold", label="target", zorder=4, **marker))
    ax.plot([target_mm[0]] * 2, [target_mm[1]] * 2, [floor, target_mm[2]], color="0.6", lw=0.7, ls=":",
            zorder=1)
    if len(p):
        s = p[int(np.argmax(servo))] if servo.any() else p[0]
        handles.append(ax.scatter(*s, s=55, marker="o", color="#2ca02c", zorder=5,
                                  label="servo start" if servo.any() else "start", **marker))
        handles.append(ax.scatter(*p[-1], s=40, marker="s", color="#d62728", zorder=6, label="end", **marker))
    ax.set_xlabel("x [mm]", labelpad=4)
    ax.set_ylabel("y [mm]", labelpad=4)
    ax.set_zlabel("z [mm]", labelpad=4)
    ax.tick_params(labelsize=8, pad=0)
    ax.view_init(elev=22, azim=-55)
    ax.legend(handles=handles, fontsize=9, loc="upper left", bbox_to_anchor=(-0.08, 1.0), framealpha=0.9)
    if not len(p):
        ax.text2D(0.5, 0.5, "no rows to draw", transform=ax.transAxes, ha="center", color="0.45",
                  fontsize=12, style="italic")


def panel_pose_error(ax, t, cols, servo, span, success):
    ax.set_title("(d) pose error", loc="left", fontweight="bold")
    ax.set_yscale("log")
    ax.set_ylabel("error [mm | deg]")
    shade_before_servo(ax, span)
    ax.plot(t, positive(cols["position_error_mm"]), color="#1f77b4", lw=1.8, label="position [mm]", **POINTS)
    ax.plot(t, positive(cols["rotation_error_deg"]), color="#d62728", lw=1.8, label="rotation [deg]", **POINTS)
    pos_tol, rot_tol = success
    if pos_tol is not None and pos_tol == rot_tol:
        ax.axhline(pos_tol, color="0.35", ls=":", lw=1.2, label=f"success tolerance ({fmt(pos_tol)} mm, deg)")
    else:
        if pos_tol is not None:
            ax.axhline(pos_tol, color="#1f77b4", ls=":", lw=1.2, label=f"tolerance {fmt(pos_tol)} mm")
        if rot_tol is not None:
            ax.axhline(rot_tol, color="#d62728", ls=":", lw=1.2, label=f"tolerance {fmt(rot_tol)} deg")
    if len(t) == 0:
        no_data(ax)
    if servo.any():
        log_floor(ax, [cols["position_error_mm"], cols["rotation_error_deg"]], servo, success)
    elif len(t) > 1:
        log_floor(ax, [cols["position_error_mm"], cols["rotation_error_deg"]], np.arange(len(t)) > 0, success)
    finish_time_axis(ax, t)
    legend(ax, span=span, loc="lower left")


# ----------------------------------------------------------------------------------------------


def title_lines(summary, servo_rows, rows, features, gain):
    """(headline, details, warning or None)."""
    scene = summary.get("scene", "?")
    status = summary.get("status", "?")
    reason = summary.get("reason", "")
    iterations = summary.get("iterations", servo_rows)
    head = (f"{scene} — {status} after {iterations} iterations — final pose error "
            f"{fmt(summary.get('position_error_mm'))} mm, {fmt(summary.get('rotation_error_deg'))} deg")
    outcome = summary.get("outcome")
    if outcome == "unobservable":
        head += (f" (pose unobservable: rank {summary.get('interaction_rank_at_target')} of 6; observable error "
                 f"{fmt(summary.get('observable_position_error_mm'))} mm, "
                 f"{fmt(summary.get('observable_rotation_error_deg'))} deg)")
    elif outcome is not None:
        head += {"recovered": " (pose recovered)", "ambiguous": " (ambiguous: pose NOT recovered)",
                 "imprecise": " (imprecise: pose NOT recovered)"}.get(
            outcome, " (failed)")
    elif summary.get("pose_recovered") is not None:  # a summary written before outcomes existed
        head += " (pose " + ("recovered)" if summary["pose_recovered"] else "NOT recovered)")
    details = []
    if reason and reason != status:
        details.append("reason: " + reason)
    details.append("features " + ", ".join(features))
    if gain is not None:
        details.append(f"gain λ = {fmt(gain) if isinstance(gain, (int, float)) else gain}")
    warning = None
    if servo_rows == 0:
        warning = ("NO SERVO ITERATIONS — the episode failed before servoing; " +
                   (f"showing its {rows} move-away rows only" if rows else "the trace has no rows"))
    return head, textwrap.shorten("  ·  ".join(details), 200, placeholder=" …"), warning


def plot(directory, out, pdf):
    if not os.path.isdir(directory):
        raise InputError(f"{directory}: no such directory")
    out_dir = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(out_dir):
        raise InputError(f"{out}: the directory {out_dir} does not exist")
    trace_path = os.path.join(directory, "trace.csv")
    summary_path = os.path.join(directory, "summary.json")
    for path in (trace_path, summary_path):
        if not os.path.isfile(path):
            raise InputError(f"{path}: no such file")
    summary = read_summary(summary_path)
    features_text = summary_key(summary_path, summary, "config.servo.features")
    features = [f.strip() for f in str(features_text).split(",") if f.strip()]
    for f in features:
        if f not in FEATURE_STYLE:
            raise InputError(f"{summary_path}: config.servo.features names an unknown feature '{f}'")
    if not features:
        raise InputError(f"{summary_path}: config.servo.features is empty")
    gain = summary_key(summary_path, summary, "config.servo.gain", default=None)
    target = summary_key(summary_path, summary, "config.target_pose")
    try:
        target_mm = np.array([float(x) for x in target][:3]) * 1e3
        if target_mm.size != 3:
            raise ValueError
    except (TypeError, ValueError):
        raise InputError(f"{summary_path}: config.target_pose is not a list of 6 numbers")
    success = (summary_key(summary_path, summary, "config.success.position_mm", default=None),
               summary_key(summary_path, summary, "config.success.rotation_deg", default=None))

    cols, phases = read_trace(trace_path)
    require_columns(trace_path, cols, ["e_" + f for f in features] +
                    ["vc_" + n for n in TWIST] + ["va_" + n for n in TWIST] +
                    ["pose_tx", "pose_ty", "pose_tz", "position_error_mm", "rotation_error_deg"])
    for p in set(phases):
        if p not in ("move_away", "approach", "servo"):
            raise InputError(f"{trace_path}: unknown phase '{p}' (expected move_away, approach or servo)")
    t = cols["time"]
    POINTS.clear()
    if len(t) < 30:
        POINTS.update(marker="o", markersize=3.5)
    servo = phases == "servo"
    # The images before the servo (a move-away, a planned move after a model search) are shaded.
    before = phases != "servo"
    span = None
    if before.any():
        end = t[int(np.argmax(servo))] if servo.any() else t[before][-1]
        label = " and ".join(name for phase, name in (("move_away", "move away"), ("approach", "planned move"))
                             if (phases == phase).any())
        span = (t[before][0], end, label)

    plt.rcParams.update({"font.size": 10, "axes.titlesize": 12, "axes.labelsize": 10,
                         "legend.fontsize": 9, "axes.spines.top": False, "axes.spines.right": False})
    fig = plt.figure(figsize=(16, 10), dpi=100)
    grid = fig.add_gridspec(2, 3, width_ratios=[1.0, 1.0, 1.05])
    ax_log = fig.add_subplot(grid[0, 0])
    ax_lin = fig.add_subplot(grid[1, 0], sharex=ax_log)
    ax_v = fig.add_subplot(grid[0, 1], sharex=ax_log)
    ax_w = fig.add_subplot(grid[1, 1], sharex=ax_log)
    ax_3d = fig.add_subplot(grid[0, 2], projection="3d")
    ax_pe = fig.add_subplot(grid[1, 2], sharex=ax_log)

    panel_feature_errors(ax_log, ax_lin, t, cols, features, servo, span, gain)
    panel_velocity(ax_v, ax_w, t, cols, span)
    panel_trajectory(ax_3d, cols, phases, target_mm)
    panel_pose_error(ax_pe, t, cols, servo, span, success)

    head, details, warning = title_lines(summary, int(servo.sum()), len(t), features, gain)
    failed = not summary.get("converged", False) or warning is not None
    red = "#a01010"
    fig.suptitle(head, fontsize=15, fontweight="bold", color=red if failed else "black", y=0.988)
    fig.text(0.5, 0.950, details, ha="center", fontsize=11, color="0.25")
    top = 0.935
    if warning:
        fig.text(0.5, 0.922, warning, ha="center", fontsize=11.5, fontweight="bold", color=red)
        top = 0.905
    fig.tight_layout(rect=(0, 0, 1, top), h_pad=1.5, w_pad=2.0)

    fig.savefig(out, dpi=100)
    written = [out]
    if pdf:
        pdf_path = os.path.splitext(out)[0] + ".pdf"
        fig.savefig(pdf_path)
        written.append(pdf_path)
    plt.close(fig)
    return written


def main(argv=None):
    parser = argparse.ArgumentParser(description="Plot a usvs episode (DIR/trace.csv, DIR/summary.json).")
    parser.add_argument("dir", metavar="DIR", help="episode directory written by `usvs run --out DIR`")
    parser.add_argument("--out", metavar="FILE.png", help="output PNG (default DIR/episode.png)")
    parser.add_argument("--pdf", action="store_true", help="also write the figure as FILE.pdf")
    args = parser.parse_args(argv)
    out = args.out or os.path.join(args.dir, "episode.png")
    try:
        written = plot(args.dir, out, args.pdf)
    except InputError as e:
        print(f"plot_trace.py: error: {e}", file=sys.stderr)
        return 2
    print("wrote " + " and ".join(written))
    return 0


if __name__ == "__main__":
    sys.exit(main())
