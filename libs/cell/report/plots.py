#!/usr/bin/env python3
"""Plots of a trackpick cell run (called by the cell's report writer).

usage: plots.py TRACE_CSV CYCLES_CSV OUT_DIR [--limit SPEED:LABEL]... [--tracks TRACKS_CSV]
TRACE_CSV: t_s, q0..q6 [rad], qd0..qd6 [rad/s], tool_speed_mps of one part's cycle.
CYCLES_CSV: index, type, outcome, cycle_s of every part.
--limit: a tool speed limit line [m/s] and its label (default: 0.5 m/s of table 4-1).
TRACKS_CSV: part, type, outcome, t_s, part_x/y/z, tool_x/y/z [m, robot base], phase, est_x/y/z,
ref_x/y/z [m] (the interception's phase, its estimate and the true position of the point it
estimates at that time; empty where none) of tracked parts.
Writes OUT_DIR/joints.png, OUT_DIR/tool_speed.png, OUT_DIR/cycles.png and, with --tracks,
OUT_DIR/tracking.png and (where the interception left estimates) OUT_DIR/estimate.png.
"""
import argparse
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return rows


def limit(text):
    speed, _, label = text.partition(":")
    return float(speed), label or f"{float(speed):g} m/s"


def belt_axis(rows):
    """Unit direction of the part's travel in the base xy plane over its first second."""
    x0, y0, t0 = float(rows[0]["part_x"]), float(rows[0]["part_y"]), float(rows[0]["t_s"])
    for r in rows:
        dx, dy = float(r["part_x"]) - x0, float(r["part_y"]) - y0
        if float(r["t_s"]) - t0 >= 1.0 and math.hypot(dx, dy) > 1e-3:
            n = math.hypot(dx, dy)
            return dx / n, dy / n
    return 1.0, 0.0


def plot_tracks(path, out, max_parts=6):
    parts = group_parts(read_csv(path))[:max_parts]
    if not parts:
        return
    cols = 2 if len(parts) > 1 else 1
    nrows = (len(parts) + cols - 1) // cols
    fig, axes = plt.subplots(nrows, cols, figsize=(9, 2.8 * nrows), squeeze=False)
    for ax, (part, prs) in zip(axes.flat, parts):
        ux, uy = belt_axis(prs)
        t0 = float(prs[0]["t_s"])
        t = [float(r["t_s"]) - t0 for r in prs]
        along = lambda r, k: float(r[f"{k}_x"]) * ux + float(r[f"{k}_y"]) * uy  # noqa: E731
        ax.plot(t, [along(r, "part") for r in prs], label="part (true)", color="tab:blue")
        ax.plot(t, [along(r, "tool") for r in prs], label="tool (measured)", color="tab:red")
        ax.set_ylabel("along the belt [m]")
        ax.set_xlabel("time since the light sensor fired [s]")
        ax.grid(True, alpha=0.3)
        gap = ax.twinx()
        gap.plot(t, [1000 * math.dist([float(r["part_x"]), float(r["part_y"]), float(r["part_z"])],
                                      [float(r["tool_x"]), float(r["tool_y"]), float(r["tool_z"])])
                     for r in prs], color="grey", linestyle=":", label="tool to part")
        gap.set_ylabel("tool to part [mm]")
        ax.set_title(f"part {part}: {prs[0]['type']}, {prs[0]['outcome']}", fontsize=9)
        if ax is axes.flat[0]:
            lines = ax.get_lines() + gap.get_lines()
            ax.legend(lines, [ln.get_label() for ln in lines], fontsize=7, loc="upper left")
    for ax in list(axes.flat)[len(parts):]:
        ax.set_visible(False)
    fig.suptitle("Tracking: each part's path along the belt against the tool's")
    fig.tight_layout()
    fig.savefig(f"{out}/tracking.png", dpi=90)
    plt.close(fig)


PHASE_COLORS = {"follow": "tab:purple", "strike": "tab:red", "approach": "tab:blue",
                "descend": "tab:cyan", "close": "tab:pink", "lift": "tab:brown",
                "done": "tab:green", "retreat": "tab:grey"}


def group_parts(rows):
    parts = []
    for r in rows:
        if not parts or parts[-1][0] != r["part"]:
            parts.append((r["part"], []))
        parts[-1][1].append(r)
    return parts


def plot_estimates(path, out, max_parts=6):
    """The interception's estimate of each tracked part minus its true position, along and across
    the belt and in height [mm], from the interception's start to the lift; its phases shaded."""
    # until the lift: from then on the part is in the hand, not where the belt carries it
    held = {"lift", "done"}
    parts = [(k, [r for r in prs if r.get("phase") and r["phase"] not in held])
             for k, prs in group_parts(read_csv(path))]
    parts = [(k, prs) for k, prs in parts if any(r.get("est_x") for r in prs)][:max_parts]
    if not parts:
        return
    cols = 2 if len(parts) > 1 else 1
    nrows = (len(parts) + cols - 1) // cols
    fig, axes = plt.subplots(nrows, cols, figsize=(9, 2.8 * nrows), squeeze=False)
    used = set()
    for ax, (part, prs) in zip(axes.flat, parts):
        ux, uy = belt_axis(prs)
        t0 = float(prs[0]["t_s"])
        # phase spans: from a sample to the next one of another phase
        start = 0
        for i in range(1, len(prs) + 1):
            if i == len(prs) or prs[i]["phase"] != prs[start]["phase"]:
                phase = prs[start]["phase"]
                t_end = float(prs[min(i, len(prs) - 1)]["t_s"]) - t0
                ax.axvspan(float(prs[start]["t_s"]) - t0, t_end, alpha=0.12, linewidth=0,
                           color=PHASE_COLORS.get(phase, "tab:olive"),
                           label=None if phase in used else phase)
                used.add(phase)
                start = i
        est = [r for r in prs if r.get("est_x")]
        t = [float(r["t_s"]) - t0 for r in est]
        dx = [float(r["est_x"]) - float(r["ref_x"]) for r in est]
        dy = [float(r["est_y"]) - float(r["ref_y"]) for r in est]
        dz = [float(r["est_z"]) - float(r["ref_z"]) for r in est]
        ax.plot(t, [1000 * (a * ux + b * uy) for a, b in zip(dx, dy)], color="tab:blue",
                marker=".", markersize=3, label=None if "along" in used else "along the belt")
        ax.plot(t, [1000 * (-a * uy + b * ux) for a, b in zip(dx, dy)], color="tab:orange",
                marker=".", markersize=3, label=None if "across" in used else "across")
        ax.plot(t, [1000 * c for c in dz], color="tab:green", marker=".", markersize=3,
                label=None if "height" in used else "height")
        used.update({"along", "across", "height"})
        ax.axhline(0, color="black", linewidth=0.6)
        ax.set_ylabel("estimate - truth [mm]")
        ax.set_xlabel("time since the interception began [s]")
        ax.grid(True, alpha=0.3)
        ax.set_title(f"part {part}: {prs[0]['type']}, {prs[0]['outcome']}", fontsize=9)
    for ax in list(axes.flat)[len(parts):]:
        ax.set_visible(False)
    handles, labels = [], []
    for ax in axes.flat:
        h, lab = ax.get_legend_handles_labels()
        handles += h
        labels += lab
    fig.legend(handles, labels, fontsize=7, loc="lower center", ncol=len(labels))
    fig.suptitle("The filter's estimate of each tracked part against the truth (until the lift)")
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    fig.savefig(f"{out}/estimate.png", dpi=90)
    plt.close(fig)


STATE_COLORS = {"arrived": "tab:grey", "recognized": "tab:olive", "planned": "tab:cyan",
                "approach": "tab:blue", "track": "tab:purple", "close": "tab:pink",
                "lift": "tab:brown", "verify": "gold", "place": "tab:orange",
                "recover": "tab:red"}
FINAL_MARKERS = {"placed": ("o", "tab:green"), "passed": ("x", "black"),
                 "missed": ("x", "tab:red"), "dropped": ("v", "tab:red")}


def plot_states(path, out, max_parts=60):
    # each part's way through the cell: one bar per state, from its change to the next
    rows = read_csv(path)
    parts = {}
    for r in rows:
        parts.setdefault(int(r["index"]), []).append((r["state"], float(r["t_s"])))
    if not parts:
        return
    indices = sorted(parts)[:max_parts]
    fig, ax = plt.subplots(figsize=(10, 1.6 + 0.22 * len(indices)))
    used = set()
    for k in indices:
        changes = parts[k]
        for (state, t0), (_, t1) in zip(changes, changes[1:]):
            ax.barh(k, t1 - t0, left=t0, height=0.7, color=STATE_COLORS.get(state, "tab:blue"),
                    label=None if state in used else state)
            used.add(state)
        state, t = changes[-1]
        if state in FINAL_MARKERS:
            marker, color = FINAL_MARKERS[state]
            ax.plot([t], [k], marker=marker, color=color, linestyle="none",
                    label=None if state in used else state)
            used.add(state)
    if len(indices) <= 30:
        ax.set_yticks(indices)
    ax.invert_yaxis()
    ax.set_xlabel("cell time [s]")
    ax.set_ylabel("part")
    ax.grid(True, axis="x", alpha=0.3)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    shown = "" if len(indices) == len(parts) else f" (the first {len(indices)} of {len(parts)})"
    ax.set_title(f"Each part's states over cell time{shown}", fontsize=10)
    fig.tight_layout()
    fig.savefig(f"{out}/states.png", dpi=90)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(usage=__doc__)
    ap.add_argument("trace")
    ap.add_argument("cycles")
    ap.add_argument("out")
    ap.add_argument("--limit", type=limit, action="append", default=[])
    ap.add_argument("--tracks")
    ap.add_argument("--states")
    args = ap.parse_args()
    trace_path, cycles_path, out = args.trace, args.cycles, args.out
    limits = args.limit or [(0.5, "tool speed limit 0.5 m/s (table 4-1)")]
    rows = read_csv(trace_path)
    if rows:
        t = [float(r["t_s"]) for r in rows]
        t0 = t[0]
        t = [x - t0 for x in t]
        fig, (ax_q, ax_qd) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
        for j in range(7):
            ax_q.plot(t, [float(r[f"q{j}"]) for r in rows], label=f"joint {j + 1}")
            ax_qd.plot(t, [float(r[f"qd{j}"]) for r in rows], label=f"joint {j + 1}")
        ax_q.set_ylabel("position [rad]")
        ax_qd.set_ylabel("velocity [rad/s]")
        ax_qd.set_xlabel("time since the light sensor fired [s]")
        ax_q.legend(ncol=4, fontsize=8, loc="upper right")
        ax_q.grid(True, alpha=0.3)
        ax_qd.grid(True, alpha=0.3)
        fig.suptitle("Joint positions and velocities of one pick-and-place cycle")
        fig.tight_layout()
        fig.savefig(f"{out}/joints.png", dpi=90)
        plt.close(fig)

        fig, ax = plt.subplots(figsize=(9, 3.2))
        ax.plot(t, [float(r["tool_speed_mps"]) for r in rows], color="tab:red")
        for (speed, label), style in zip(limits, ["--", ":", "-."]):
            ax.axhline(speed, color="grey", linestyle=style, linewidth=1, label=label)
        ax.set_xlabel("time since the light sensor fired [s]")
        ax.set_ylabel("tool speed [m/s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
        fig.tight_layout()
        fig.savefig(f"{out}/tool_speed.png", dpi=90)
        plt.close(fig)

    cycles = read_csv(cycles_path)
    if cycles:
        colors = {"placed_correct": "tab:green", "placed_wrong": "tab:orange", "passed": "tab:grey",
                  "dropped": "tab:red", "missed": "black", "pending": "tab:blue"}
        fig, ax = plt.subplots(figsize=(9, 3.2))
        idx = [int(r["index"]) for r in cycles]
        ax.bar(idx, [float(r["cycle_s"]) for r in cycles],
               color=[colors.get(r["outcome"], "tab:blue") for r in cycles])
        ax.set_xlabel("part")
        ax.set_ylabel("cycle time [s]")
        ax.set_title("Cycle time per part (green: placed on the right platform)")
        ax.grid(True, axis="y", alpha=0.3)
        fig.tight_layout()
        fig.savefig(f"{out}/cycles.png", dpi=90)
        plt.close(fig)
    if args.tracks:
        plot_tracks(args.tracks, out)
        plot_estimates(args.tracks, out)
    if args.states:
        plot_states(args.states, out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
