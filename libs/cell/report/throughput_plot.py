#!/usr/bin/env python3
"""Success and parts per minute against belt speed of `trackpick eval throughput` results.

usage: throughput_plot.py OUT.svg RESULTS.json
RESULTS.json is what `trackpick eval throughput` writes (OUT/results.json): one run per belt speed
and part spacing. For every belt speed the spacing with the most parts per minute is drawn: its
success rate (left axis) and parts per minute (right axis), each point labelled with its spacing.
Writes OUT.svg (or .png by the suffix) and exits non-zero with a message naming the bad file.
"""
import sys

import matplotlib

matplotlib.use("Agg")
matplotlib.rcParams["svg.hashsalt"] = "trackpick"  # the same SVG for the same data
import matplotlib.pyplot as plt  # noqa: E402

from eval_json import read_eval_json  # noqa: E402


def best_per_speed(path):
    j = read_eval_json(path, "throughput", "results")
    best = {}
    for r in j["results"]:
        try:
            v = float(r["belt_speed_mps"])
            d = float(r["spacing_m"])
            ppm = float(r["parts_per_minute"])
            ok = 100.0 * float(r["success_rate"])
        except (KeyError, TypeError, ValueError) as e:
            raise SystemExit(f"{path}: a result lacks a number ({e})")
        if v not in best or ppm > best[v][1]:
            best[v] = (d, ppm, ok)
    return j, best


def main():
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    out_path, path = sys.argv[1], sys.argv[2]
    j, best = best_per_speed(path)
    if not best:
        raise SystemExit("no results to plot")
    speeds = sorted(best)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.plot(speeds, [best[v][2] for v in speeds], marker="o", color="tab:blue", label="placed [%]")
    ax.axhline(95, color="grey", linestyle=":", linewidth=1, label="95 % placed")
    ax.set_xlabel("belt speed [m/s]")
    ax.set_ylabel("parts placed [%]")
    ax.set_ylim(-3, 103)
    ax.grid(True, alpha=0.3)
    ax2 = ax.twinx()
    ax2.plot(speeds, [best[v][1] for v in speeds], marker="s", color="tab:orange",
             label="parts per minute")
    ax2.set_ylabel("parts per minute (placed)")
    ax2.set_ylim(bottom=0)
    for v in speeds:
        ax2.annotate(f"{best[v][0]:.2f} m", (v, best[v][1]), textcoords="offset points",
                     xytext=(4, 4), fontsize=7)
    lines = ax.get_legend_handles_labels()
    lines2 = ax2.get_legend_handles_labels()
    ax.legend(lines[0] + lines2[0], lines[1] + lines2[1], fontsize=8, loc="lower left")
    ax.set_title(f"continuous line, {j.get('mode', '?')}, {j.get('strategy', '?')}, "
                 f"cap {j.get('velocity_ratio_cap', 0)}", fontsize=9)
    fig.tight_layout()
    fig.savefig(out_path, metadata={"Date": None} if out_path.endswith(".svg") else None)
    plt.close(fig)
    return 0


if __name__ == "__main__":
    sys.exit(main())
