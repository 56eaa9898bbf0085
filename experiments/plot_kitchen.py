#!/usr/bin/env python3
"""Draws the first paper's Fig. 6 (InlierIndex and OverlappingIndex over views) and Fig. 7
(primitives added, removed and modified over views) from a primscene metrics.csv.

usage: plot_kitchen.py METRICS_CSV OUT_DIR
       plot_kitchen.py --wait
Writes OUT_DIR/fig6.png and OUT_DIR/fig7.png. Exit code 2 for a missing or malformed CSV.
With --wait it imports matplotlib first (most of its run time) and then reads METRICS_CSV and
OUT_DIR, one per line, from stdin: `primscene run` starts it at a low priority before the views
and hands it the paths at the end. It exits 0 without drawing if stdin closes before both lines.
"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")  # headless
import matplotlib.pyplot as plt  # noqa: E402

REQUIRED = ["view", "inlier_index", "overlapping_index", "added", "removed", "modified"]


def save(fig, ax, ylabel, legend_loc, title, path):
    """Common axes dressing of both figures, then write and close."""
    ax.set_xlabel("view")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(loc=legend_loc)
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv):
    if len(argv) == 2 and argv[1] == "--wait":
        lines = [sys.stdin.readline() for _ in range(2)]
        if not all(line.endswith("\n") for line in lines):
            return 0
        argv = [argv[0]] + [line[:-1] for line in lines]
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    path, out_dir = argv[1], argv[2]
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        print(f"plot_kitchen.py: cannot read {path}: {e}", file=sys.stderr)
        return 2
    if not rows or any(k not in rows[0] for k in REQUIRED):
        print(f"plot_kitchen.py: {path}: expected columns {REQUIRED}", file=sys.stderr)
        return 2
    try:
        view = [int(r["view"]) for r in rows]
        values = {k: [float(r[k]) for r in rows] for k in REQUIRED if k != "view"}
    except (TypeError, ValueError) as e:  # a word where a number belongs, a short row (None)
        print(f"plot_kitchen.py: {path}: malformed row: {e}", file=sys.stderr)
        return 2
    col = lambda k: values[k]

    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ax.plot(view, col("inlier_index"), "-o", ms=3, label="InlierIndex (eq. 8)")
    ax.plot(view, col("overlapping_index"), "-s", ms=3, label="OverlappingIndex (eq. 9)")
    ax.set_ylim(0, 1.05)
    save(fig, ax, "index", "lower right", "Fused primitives vs. ground truth over the kitchen sequence",
         os.path.join(out_dir, "fig6.png"))

    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    ax.plot(view, col("added"), "-o", ms=3, label="added")
    ax.plot(view, col("removed"), "-^", ms=3, label="removed")
    ax.plot(view, col("modified"), "-s", ms=3, label="modified")
    save(fig, ax, "primitives", "upper right", "Primitives added, removed and modified per view",
         os.path.join(out_dir, "fig7.png"))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
