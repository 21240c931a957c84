#!/usr/bin/env python3
"""Figures of a `forceline analyse` file: force lines with random-walk lines over them
(paper fig. 2), boundary tractions DEM vs random walks with standard errors (fig. 4), and
the drift profile (fig. 3).  usage: plot_analysis.py ANALYSIS.h5 [OUTDIR]"""
import os
import sys

import h5py
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main():
    path = sys.argv[1]
    out = sys.argv[2] if len(sys.argv) > 2 else os.path.dirname(os.path.abspath(path))
    os.makedirs(out, exist_ok=True)
    f = h5py.File(path, "r")
    axisym = bool(f.attrs["axisymmetric"])
    lat = "r / d_p" if axisym else "x / d_p"
    made = []

    fig, ax = plt.subplots(figsize=(5, 6))
    if "release_time" in f["fields"]:  # background: deposition time lambda = t / T (fig. 7d-f)
        g = f["grid"].attrs
        ce = g["c0"] + g["dc"] * np.arange(int(g["nc"]) + 1)
        ze = g["dz"] * np.arange(int(g["nz"]) + 1)
        T = float(f["fields"].attrs["deposition_end"]) or 1.0
        m = ax.pcolormesh(ce, ze, np.ma.masked_invalid(f["fields/release_time"][()] / T),
                          cmap="viridis", vmin=0, vmax=1, alpha=0.35, shading="flat")
        fig.colorbar(m, ax=ax, label=r"deposition time $\lambda = t/T$", shrink=0.7)
    for k in f["lines/force"]:
        xy = f["lines/force"][k][()]
        ax.plot(xy[:, 0], xy[:, 1], color="black", lw=1)
    for k in f["lines/random_walk"]:
        xy = f["lines/random_walk"][k][()]
        ax.plot(xy[:, 0], xy[:, 1], "--", color="tab:red", lw=1)
    ax.set_xlabel(lat)
    ax.set_ylabel("height above the base / d_p")
    ax.set_title("force lines (black) and random-walk lines (red dashed)", fontsize=9)
    ax.set_aspect("equal")
    fig.tight_layout()
    made.append(os.path.join(out, "force_lines.png"))
    fig.savefig(made[-1], dpi=110)

    fig, axs = plt.subplots(1, 2, figsize=(10, 4))
    b, rw = f["base_sigma_zz"], f["base_sigma_zz_rw"]
    axs[0].errorbar(b["coordinate"][()], b["value"][()], yerr=b["stderr"][()], fmt="s", color="0.4",
                    label="DEM", ms=4)
    axs[0].errorbar(rw["coordinate"][()], rw["value"][()], yerr=rw["stderr"][()], fmt="o", mfc="none",
                    color="tab:blue", label="random walks", ms=4)
    axs[0].set_xlabel(lat)
    axs[0].set_ylabel(r"base $\sigma_{zz}$ / ($m_p g / d_p^2$)")
    axs[0].legend()
    w, wr = f["wall_shear"], f["wall_shear_rw"]
    axs[1].errorbar(w["coordinate"][()], w["value"][()], yerr=w["stderr"][()], fmt="s", color="0.4",
                    label="DEM", ms=4)
    axs[1].errorbar(wr["coordinate"][()], wr["value"][()], yerr=wr["stderr"][()], fmt="o", mfc="none",
                    color="tab:blue", label="random walks", ms=4)
    axs[1].set_xlabel("height above the base / d_p")
    axs[1].set_ylabel(r"wall $\sigma_{xz}$ (both walls) / ($m_p g / d_p^2$)")
    axs[1].legend()
    fig.suptitle(f"{f.attrs['states']} static states")
    fig.tight_layout()
    made.append(os.path.join(out, "tractions.png"))
    fig.savefig(made[-1], dpi=110)

    cubic = f["drift/fits"].get("cubic")
    fig, axs = plt.subplots(1, 2 if cubic else 1, figsize=(10 if cubic else 5, 4), squeeze=False)
    ax = axs[0, 0]
    c, u = f["drift/u_profile_coordinate"][()], f["drift/u_profile"][()]
    ax.plot(c, u, "o-")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel(lat)
    ax.set_ylabel("drift $u$ (averaged over the depth window)")
    if cubic:
        draw_cubic(axs[0, 1], cubic, axisym)
    fig.tight_layout()
    made.append(os.path.join(out, "drift.png"))
    fig.savefig(made[-1], dpi=110)
    for m in made:
        print(m)



def draw_cubic(ax, cubic, axisym):
    """Paper fig. 12e: u against s = r / R_z, bins sized by their step counts, with the
    cubic fit of eq. 2.7b (group /drift/fits/cubic of an analysis file)."""
    w = cubic["weight"][()]
    ax.scatter(cubic["s"][()], cubic["u"][()], s=30 * w / w.max(), color="0.4", label="bins")
    a, b, cc = cubic["params"][()]
    ss = np.linspace(0, 1, 101)
    ax.plot(ss, a * ss + b * ss**2 + cc * ss**3, color="tab:red",
            label="fit %.2f s %+.2f s$^2$ %+.2f s$^3$ (eq. 2.7b)" % (a, b, cc))
    ax.plot(ss, 0.32 * ss + 0.3 * ss**2 - 0.44 * ss**3, "--", color="k", lw=0.8,
            label="paper, 3-D rained pile")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("$s = r / R_z$" if axisym else "$s = |x| / R_z$")
    ax.set_ylabel("drift $u$")
    ax.legend(fontsize=8)

if __name__ == "__main__":
    main()
