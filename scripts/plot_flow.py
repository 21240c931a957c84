#!/usr/bin/env python3
"""Figures of the deposition flow in a `forceline analyse` file (group /flow; paper figs. 7
and 8, Appendix B): for every snapshot time

  flow_SSSS.png         streamlines of the ensemble-mean velocity over the magnitude of the
                        displacement s up to the next snapshot (the mean speed where there is
                        no next snapshot);
  force_lines_SSSS.png  the force lines of the snapshot's contact network over the scaled
                        deposition time lambda = t_release / T (T: the last release time);

and flow_summary.png: both rows for three times (early, middle, late) that every
realisation reached, as fig. 7.
usage: plot_flow.py ANALYSIS.h5 OUTDIR [--every K]   (K: every K-th snapshot, default 1)
"""
import os
import sys

import h5py
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402


def grid_edges(f):
    g = f["grid"].attrs
    c = g["c0"] + g["dc"] * np.arange(int(g["nc"]) + 1)
    z = g["dz"] * np.arange(int(g["nz"]) + 1)  # heights above the base
    return c, z


def lines(group):
    return [group[k][()] for k in sorted(group, key=int)]


def flow_field(s):
    """The background of a streamline panel: displacement if there is a next snapshot."""
    if "displacement" in s:
        return s["displacement"][()], (r"displacement $s$ in $\Delta t$ = %.3g $(d_p/g)^{1/2}$ / $d_p$"
                                       % s.attrs["interval"])
    return s["speed"][()], r"mean speed / $(g d_p)^{1/2}$ (last snapshot: no displacement)"


def log_norm(fields):
    pos = np.concatenate([v[np.isfinite(v) & (v > 0)] for v in fields])
    if pos.size == 0:
        return LogNorm(1e-4, 1.0)
    lo = max(np.percentile(pos, 2), 1e-4)
    return LogNorm(lo, max(pos.max(), 10 * lo))


def draw_flow(ax, f, s, norm=None, cbar=True):
    """Streamlines (white, arrow halfway) over the displacement magnitude."""
    c, z = grid_edges(f)
    field, label = flow_field(s)
    m = ax.pcolormesh(c, z, np.ma.masked_invalid(field), cmap="magma",
                      norm=norm or log_norm([field]), shading="flat")
    for xy in lines(s["streamlines"]):
        if len(xy) > 1:
            ax.plot(xy[:, 0], xy[:, 1], color="white", lw=0.8)
            k = len(xy) // 2
            if len(xy) > 8:
                ax.annotate("", xy=xy[min(k + 2, len(xy) - 1)], xytext=xy[k],
                            arrowprops=dict(arrowstyle="-|>", color="white", lw=0.6,
                                            mutation_scale=8))
    if cbar:
        ax.figure.colorbar(m, ax=ax, label=label, shrink=0.8)
    return m


def draw_force_lines(ax, f, s, T, cbar=True):
    """Force lines (black) over lambda = release time / T, in the dense part (where the
    force lines are traced: solid fraction >= /flow's dense_fraction)."""
    c, z = grid_edges(f)
    lam = s["release_time"][()] / T if T > 0 else s["release_time"][()]
    lam[s["solid_fraction"][()] < f["flow"].attrs["dense_fraction"]] = np.nan
    m = ax.pcolormesh(c, z, np.ma.masked_invalid(lam), cmap="viridis", vmin=0, vmax=1,
                      shading="flat")
    for xy in lines(s["force_lines"]):
        if len(xy) > 1:
            ax.plot(xy[:, 0], xy[:, 1], color="black", lw=0.9)
    if cbar:
        ax.figure.colorbar(m, ax=ax, label=r"deposition time $\lambda = t/T$", shrink=0.8)
    return m


def window(f, s):
    """Heights shown: the packing's top (its highest bin with solid fraction >= F) plus
    0.6 W above it, and at most 3 W below it (W the grid's width), so that a tall silo
    shows its growing free-surface region as paper fig. 8 does."""
    c, z = grid_edges(f)
    width = c[-1] - c[0]
    dense = s["solid_fraction"][()] >= f["flow"].attrs["dense_fraction"]
    # the packing: dense bins connected to the bottom row (not a dense clump of falling grains)
    packed = np.zeros_like(dense)
    todo = [(0, i) for i in np.nonzero(dense[0])[0]]
    while todo:
        k, i = todo.pop()
        if packed[k, i]:
            continue
        packed[k, i] = True
        for kk, ii in ((k + 1, i), (k - 1, i), (k, i + 1), (k, i - 1)):
            if 0 <= kk < dense.shape[0] and 0 <= ii < dense.shape[1] and dense[kk, ii]:
                todo.append((kk, ii))
    rows = np.nonzero(packed.any(axis=1))[0]
    if rows.size == 0:  # no packing yet
        return z[0], z[-1]
    top = z[rows[-1] + 1]
    return max(z[0], top - 3 * width), min(z[-1], top + 0.6 * width)


def label(ax, f, s, what):
    lat = "r / $d_p$" if bool(f.attrs["axisymmetric"]) else "x / $d_p$"
    ax.set_xlabel(lat)
    ax.set_ylabel("height above the base / $d_p$")
    if what == "streamlines":  # the scale of the mean flow in the packing
        dense = s["solid_fraction"][()] >= f["flow"].attrs["dense_fraction"]
        v = np.hypot(s["velocity_c"][()], s["velocity_z"][()])[dense]
        if v.size:
            what += ", median |v| in the packing %.2g $(g d_p)^{1/2}$" % np.nanmedian(v)
    ax.set_title("%s\nt = %.1f $(d_p/g)^{1/2}$, %d realisations" %
                 (what, s.attrs["time"], int(s.attrs["states"])), fontsize=9)
    ax.set_aspect("equal")
    ax.set_ylim(*window(f, s))
    ax.set_facecolor("0.85")  # bins without grains


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    path, out = sys.argv[1], sys.argv[2]
    every = int(sys.argv[sys.argv.index("--every") + 1]) if "--every" in sys.argv else 1
    os.makedirs(out, exist_ok=True)
    f = h5py.File(path, "r")
    if "flow" not in f:
        sys.exit(path + ": no /flow group (the ensemble has no snapshots, or --no-flow)")
    fl = f["flow"]
    T = float(fl.attrs["deposition_end"])
    names = sorted(fl, key=int)
    c, z = grid_edges(f)
    tall = max(np.subtract(*window(f, fl[n])[::-1]) for n in names) / (c[-1] - c[0])
    size = (6.5, 5 * tall + 1.5) if tall < 1 else (3 + 6 / tall, 7.5)  # panel 5 wide or 6 tall
    made = []
    # one colour scale for every snapshot's displacement (frames of a movie compare)
    movie_norm = log_norm([fl[n]["displacement"][()] for n in names if "displacement" in fl[n]])
    for name in names[::every]:
        s = fl[name]
        for kind, what in (("flow", "streamlines"), ("force_lines", "force lines")):
            fig, ax = plt.subplots(figsize=size)
            if kind == "flow":
                draw_flow(ax, f, s, norm=movie_norm if "displacement" in s else None)
            else:
                draw_force_lines(ax, f, s, T)
            label(ax, f, s, what)
            fig.tight_layout()
            made.append(os.path.join(out, "%s_%s.png" % (kind, name)))
            fig.savefig(made[-1], dpi=120)
            plt.close(fig)
    # summary (fig. 7 layout): three times with every realisation and a next snapshot,
    # streamlines above (one colour scale), force lines below
    most = max(int(fl[n].attrs["states"]) for n in names)
    full = [n for n in names if int(fl[n].attrs["states"]) == most and "displacement" in fl[n]
            and len(fl[n]["force_lines"]) > 0] or names  # a packing has formed
    pick = [full[len(full) // 6], full[len(full) // 2], full[-1]] if len(full) >= 3 else full
    norm = log_norm([flow_field(fl[n])[0] for n in pick])
    fig, axs = plt.subplots(2, len(pick), figsize=(size[0] * 0.75 * len(pick), 2 * size[1] * 0.8),
                            squeeze=False)
    for j, name in enumerate(pick):
        s = fl[name]
        top = draw_flow(axs[0, j], f, s, norm=norm, cbar=False)
        label(axs[0, j], f, s, "streamlines")
        bottom = draw_force_lines(axs[1, j], f, s, T, cbar=False)
        label(axs[1, j], f, s, "force lines")
    fig.tight_layout()
    fig.colorbar(top, ax=list(axs[0]), label=flow_field(fl[pick[-1]])[1], shrink=0.8, pad=0.01)
    fig.colorbar(bottom, ax=list(axs[1]), label=r"deposition time $\lambda = t/T$", shrink=0.8,
                 pad=0.01)
    made.append(os.path.join(out, "flow_summary.png"))
    fig.savefig(made[-1], dpi=120)
    for m in made:
        print(m)


if __name__ == "__main__":
    main()
