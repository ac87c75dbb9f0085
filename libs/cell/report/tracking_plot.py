#!/usr/bin/env python3
"""Success rate against velocity ratio of `trackpick eval tracking` results.

usage: tracking_plot.py OUT.svg RESULTS.json [RESULTS.json ...]
Each RESULTS.json is what `trackpick eval tracking` writes (OUT/results.json). One line per (mode, strategy,
belt speed, faults); x is the velocity-ratio cap of the run (the measured ratio when the run had
no cap), y the success rate. The 90 % level and the thesis's working ratio 1.4 are marked.
Writes OUT.svg (or .png by the suffix) and exits non-zero with a message naming the bad file.
"""
import sys

import matplotlib

matplotlib.use("Agg")
matplotlib.rcParams["svg.hashsalt"] = "trackpick"  # the same SVG for the same data
import matplotlib.pyplot as plt  # noqa: E402

from eval_json import read_eval_json  # noqa: E402


def load(path):
    return read_eval_json(path, "tracking", "results")


def series(j, path):
    out = {}
    for r in j["results"]:
        try:
            cap = float(r.get("velocity_ratio_cap", 0.0))
            x = cap if cap > 0 else float(r["velocity_ratio"])
            y = 100.0 * float(r["success_rate"])
            v = float(r["belt_speed_mps"])
            n = int(r.get("parts", 0))
        except (KeyError, TypeError, ValueError) as e:
            raise SystemExit(f"{path}: a result lacks a number ({e})")
        strategy = r.get("strategy", j.get("strategy", "?"))
        faults = j.get("faults", "none")
        label = f"{j.get('mode', '?')}, {strategy}, {v:.2f} m/s"
        if faults not in ("none", ""):
            label += ", faults"
        out.setdefault(label, []).append((x, y, n))
    return out


def main():
    if len(sys.argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    out_path, paths = sys.argv[1], sys.argv[2:]
    lines = {}
    for p in paths:
        for label, pts in series(load(p), p).items():
            lines.setdefault(label, []).extend(pts)
    if not lines:
        raise SystemExit("no results to plot")
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for label in sorted(lines):
        pts = sorted(lines[label])
        ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=label)
    ax.axhline(90, color="grey", linestyle=":", linewidth=1, label="90 % success")
    ax.axvline(1.4, color="grey", linestyle="--", linewidth=1, label="ratio 1.4 (thesis)")
    ax.set_xlabel("velocity ratio cap (max tool speed / belt speed)")
    ax.set_ylabel("parts placed [%]")
    ax.set_ylim(-3, 103)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(out_path, metadata={"Date": None} if out_path.endswith(".svg") else None)
    plt.close(fig)
    return 0


if __name__ == "__main__":
    sys.exit(main())
