#!/usr/bin/env python3
"""The resident set and the queue depths of a `trackpick eval soak` run against the parts served.

usage: soak_plot.py OUT.png SOAK.json
SOAK.json is what `trackpick eval soak` writes (OUT/soak.json). Top: the resident set [MB] of every
sample and its anonymous part (the heap), the warm-up shaded. Bottom: the depths of the queues that could grow with the run (the
line's queue, the parts in flight, the light-sensor edges not yet taken) on the left axis, the
high-water marks of the control logger's ring and the recording's queue [messages] on the right.
Writes OUT.png (or .svg by the suffix) and exits non-zero with a message naming the bad file.
"""
import sys

import matplotlib

matplotlib.use("Agg")
matplotlib.rcParams["svg.hashsalt"] = "trackpick"  # the same SVG for the same data
import matplotlib.pyplot as plt  # noqa: E402

from eval_json import read_eval_json  # noqa: E402


def load(path):
    j = read_eval_json(path, "soak", "samples", "soak results")
    keys = ("parts", "rss_kb", "line_parts", "in_flight", "arrivals", "log_ring_high_water",
            "record_queue_high_water_messages")
    rows = []
    for s in j["samples"]:
        try:
            rows.append({k: float(s[k]) for k in keys})
        except (KeyError, TypeError, ValueError) as e:
            raise SystemExit(f"{path}: a sample lacks a number ({e})")
    return j, rows


def main():
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    out_path, path = sys.argv[1], sys.argv[2]
    j, rows = load(path)
    if not rows:
        raise SystemExit(f"{path}: no samples to plot")
    x = [r["parts"] for r in rows]
    warmup = float(j.get("memory", {}).get("warmup_parts", 0))
    fig, (ax, bx) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    ax.plot(x, [r["rss_kb"] / 1024.0 for r in rows], color="tab:blue", linewidth=1,
            label="resident set")
    anon = [s.get("rss_anon_kb") for s in j["samples"]]
    if all(isinstance(a, (int, float)) and a > 0 for a in anon):
        ax.plot(x, [a / 1024.0 for a in anon], color="tab:green", linewidth=1,
                label="its anonymous part (heap)")
    if warmup > 0:
        ax.axvspan(0, warmup, color="grey", alpha=0.15, label=f"warm-up ({warmup:.0f} parts)")
    ax.legend(fontsize=8, loc="lower right")
    ax.set_ylabel("resident set [MB]")
    ax.set_ylim(bottom=0)
    ax.grid(True, alpha=0.3)
    m = j.get("memory", {})
    ax.set_title(f"soak: {j.get('scenario', '?')}, {j.get('belt_speed_mps', 0):.2f} m/s, "
                 f"spacing {j.get('spacing', '?')} m; RSS {m.get('max_growth_pct', 0):+.2f} % "
                 f"after the warm-up, {m.get('slope_kb_per_100_parts', 0):.0f} kB / 100 parts",
                 fontsize=9)
    for key, label in (("line_parts", "line queue"), ("in_flight", "parts in flight"),
                       ("arrivals", "sensor edges pending")):
        bx.step(x, [r[key] for r in rows], where="post", linewidth=1, label=label)
    bx.set_ylabel("parts")
    bx.set_xlabel("parts served")
    bx.set_ylim(bottom=0)
    bx.grid(True, alpha=0.3)
    cx = bx.twinx()
    cx.plot(x, [r["log_ring_high_water"] for r in rows], color="tab:red", linestyle="--",
            linewidth=1, label="log ring high-water")
    cx.plot(x, [r["record_queue_high_water_messages"] for r in rows], color="tab:purple",
            linestyle=":", linewidth=1, label="record queue high-water")
    cx.set_ylabel("messages")
    cx.set_ylim(bottom=0)
    h1, l1 = bx.get_legend_handles_labels()
    h2, l2 = cx.get_legend_handles_labels()
    bx.legend(h1 + h2, l1 + l2, fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(out_path, metadata={"Date": None} if out_path.endswith(".svg") else None)
    plt.close(fig)
    return 0


if __name__ == "__main__":
    sys.exit(main())
