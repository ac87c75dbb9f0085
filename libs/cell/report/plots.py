#!/usr/bin/env python3
"""Plots of a trackpick cell run (called by the cell's report writer).

usage: plots.py TRACE_CSV CYCLES_CSV OUT_DIR
TRACE_CSV: t_s, q0..q6 [rad], qd0..qd6 [rad/s], tool_speed_mps of one part's cycle.
CYCLES_CSV: index, type, outcome, cycle_s of every part.
Writes OUT_DIR/joints.png, OUT_DIR/tool_speed.png and OUT_DIR/cycles.png.
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return rows


def main():
    if len(sys.argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    trace_path, cycles_path, out = sys.argv[1:]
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
        ax.axhline(0.5, color="grey", linestyle="--", linewidth=1, label="tool speed limit 0.5 m/s (table 4-1)")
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
    return 0


if __name__ == "__main__":
    sys.exit(main())
