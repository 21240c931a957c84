#!/usr/bin/env python3
"""Free surfaces h(r) of 3-D piles from forceline state files and LAMMPS dumps, in one
figure of panels, for the forceline-LAMMPS comparison of docs/DEPOSITION.md.

    python3 scripts/plot_pile_surfaces.py OUT.png --R 20 \\
        --panel "rained pile, R = 20" forceline=DIR/realisation_00000/state.h5 \\
                LAMMPS=LMPDIR/lammps_final.dump \\
        --panel "funnel pile, R = 20" ...

The surface is forceline's (ensemble::free_surface): the highest top of a mobile sphere in
bins of 1 d_p along r, then a three-bin running mean; the shaded band is the range of the
angle-of-repose fit (0.25 R .. 0.8 R). Mobile grains: type 1 (forceline states store the
frozen base as type 2, as scripts/lammps_pile.py makes LAMMPS do).
"""
import argparse

import h5py
import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def load_state(path):
    with h5py.File(path, "r") as f:
        p = f["particles"]
        mobile = p["type"][:] == 1
        return tuple(p[k][:][mobile] for k in ("x", "y", "z", "radius"))


def load_dump(path):
    lines = open(path).read().split("\n")
    head = max(k for k, line in enumerate(lines) if line.startswith("ITEM: ATOMS"))
    cols = lines[head].split()[2:]
    rows = np.array([[float(v) for v in line.split()] for line in lines[head + 1:] if line.strip()])
    c = {name: rows[:, k] for k, name in enumerate(cols)}
    mobile = c["type"] == 1
    return tuple(c[k][mobile] for k in ("x", "y", "z", "radius"))


def surface(x, y, z, r, R):
    radial = np.hypot(x, y)
    nb = int(np.ceil(R + 1))
    top = np.full(nb, np.nan)
    for k in range(nb):
        inside = (radial >= k) & (radial < k + 1)
        if inside.any():
            top[k] = (z + r)[inside].max()
    smooth = np.array([np.nanmean(top[max(0, k - 1):k + 2]) for k in range(nb)])
    return np.arange(nb) + 0.5, smooth


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out")
    ap.add_argument("--R", type=float, required=True, help="pile (deletion) radius, d_p")
    ap.add_argument("--panel", nargs="+", action="append", required=True,
                    metavar=("TITLE", "LABEL=PATH"), help="a panel: its title, then curves")
    a = ap.parse_args()
    fig, axes = plt.subplots(1, len(a.panel), figsize=(5 * len(a.panel), 3.6), sharey=True,
                             squeeze=False)
    for ax, (title, *curves) in zip(axes[0], a.panel):
        for curve in curves:
            label, path = curve.rsplit("=", 1)  # labels may hold "=", paths seldom do
            data = load_state(path) if path.endswith(".h5") else load_dump(path)
            ax.plot(*surface(*data, a.R), label=label)
        ax.axvspan(0.25 * a.R, 0.8 * a.R, color="0.9", zorder=0)
        ax.set_title(title)
        ax.set_xlabel("r / d_p")
        ax.legend(fontsize=8)
    axes[0][0].set_ylabel("free surface height / d_p")
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)


if __name__ == "__main__":
    main()
