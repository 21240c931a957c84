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


def label(ax, f, s, what):
    lat = "r / $d_p$" if bool(f.attrs["axisymmetric"]) else "x / $d_p$"
    ax.set_xlabel(lat)
    ax.set_ylabel("height above the base / $d_p$")
    ax.set_title("%s, t = %.1f $(d_p/g)^{1/2}$ (%d realisations)" %
                 (what, s.attrs["time"], int(s.attrs["states"])), fontsize=9)
    ax.set_aspect("equal")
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
    size = (6.5, 6.5 * (z[-1] - z[0]) / (c[-1] - c[0]) + 1.2)
    made = []
    for name in names[::every]:
        s = fl[name]
        for kind, draw, what in (("flow", draw_flow, "streamlines"),
                                 ("force_lines", None, "force lines")):
            fig, ax = plt.subplots(figsize=size)
            if draw is None:
                draw_force_lines(ax, f, s, T)
            else:
                draw(ax, f, s)
            label(ax, f, s, what)
            fig.tight_layout()
            made.append(os.path.join(out, "%s_%s.png" % (kind, name)))
            fig.savefig(made[-1], dpi=120)
            plt.close(fig)
    # summary (fig. 7 layout): three times with every realisation and a next snapshot,
    # streamlines above (one colour scale), force lines below
    full = [n for n in names if int(fl[n].attrs["states"]) == max(int(fl[m].attrs["states"]) for m in names)
            and "displacement" in fl[n]] or names
    pick = [full[len(full) // 6], full[len(full) // 2], full[-1]] if len(full) >= 3 else full
    norm = log_norm([flow_field(fl[n])[0] for n in pick])
    fig, axs = plt.subplots(2, len(pick), figsize=(4.2 * len(pick), 2 * size[1] * 4.2 / size[0] + 0.5),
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
