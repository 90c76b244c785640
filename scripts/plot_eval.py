#!/usr/bin/python3
"""Plots of a `graspflow eval --out DIR` run, as the reference's figures show them.

Usage: /usr/bin/python3 scripts/plot_eval.py TRIALS.csv OUT_DIR PROTOCOL

Writes, each to a temporary file renamed into place:
  OUT_DIR/errors_box.png      box plots of the x / y / z absolute errors of the blob centre, the initial
                              centroid and the grasp centroid (cm)
  OUT_DIR/errors_planar.png   scatter of the planar errors (top: x, y; side: lateral, vertical) of each
                              estimate, coloured by its 3D error (cm)
"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ESTIMATES = [("blob", "blob centre"), ("initial", "initial centroid"), ("grasp", "grasp centroid")]


def column(rows, key):
    out = []
    for r in rows:
        v = r.get(key, "")
        out.append(float(v) if v not in ("", None) else None)
    return out


def save(fig, path):
    tmp = os.path.join(os.path.dirname(path) or ".", ".tmp_" + os.path.basename(path))
    fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    os.replace(tmp, path)


def main():
    if len(sys.argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    trials_csv, out_dir, protocol = sys.argv[1:]
    with open(trials_csv, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        print("plot_eval: no trials in " + trials_csv, file=sys.stderr)
        return 1
    os.makedirs(out_dir, exist_ok=True)
    n = len(rows)

    fig, axes = plt.subplots(1, 3, figsize=(12, 4), sharey=False)
    for ax, (key, title) in zip(axes, ESTIMATES):
        data, labels = [], []
        for c in ("dx", "dy", "dz"):
            vals = [abs(v) for v in column(rows, f"{key}_{c}_cm") if v is not None]
            data.append(vals)
            labels.append(c[1])
        if any(data):
            ax.boxplot([d if d else [float("nan")] for d in data], labels=labels)
        ax.set_title(f"{title} (n = {len(data[0])})")
        ax.set_ylabel("absolute error (cm)")
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"graspflow eval, protocol {protocol}, {n} trials: absolute errors per axis")
    fig.tight_layout()
    save(fig, os.path.join(out_dir, "errors_box.png"))

    xlabel, ylabel = ("x error (cm)", "y error (cm)") if protocol == "top" else ("lateral error (cm)",
                                                                                 "vertical error (cm)")
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2))
    for ax, (key, title) in zip(axes, ESTIMATES):
        p1, p2, e3 = column(rows, f"{key}_p1_cm"), column(rows, f"{key}_p2_cm"), column(rows, f"{key}_err3d_cm")
        pts = [(a, b, c) for a, b, c in zip(p1, p2, e3) if a is not None and b is not None and c is not None]
        if pts:
            sc = ax.scatter([p[0] for p in pts], [p[1] for p in pts], c=[p[2] for p in pts], cmap="viridis", s=22)
            fig.colorbar(sc, ax=ax, label="3D error (cm)")
        ax.axhline(0, color="grey", lw=0.5)
        ax.axvline(0, color="grey", lw=0.5)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"{title} (n = {len(pts)})")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"graspflow eval, protocol {protocol}: planar errors coloured by 3D error")
    fig.tight_layout()
    save(fig, os.path.join(out_dir, "errors_planar.png"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
