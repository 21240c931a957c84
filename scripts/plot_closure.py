#!/usr/bin/python3
"""Render the closure's HDF5 output (forceline closure CASE.json) as PNG figures.

usage: scripts/plot_closure.py OUT.h5 [OUT2.h5 ...] --out DIR

One figure per file: the sigma_zz field in (x, depth) with the free surface / walls, the base
profiles sigma_zz(x) and sigma_xz(x) (as the paper's figs. 4a,b and 5c), and the wall shear and
cross-section mean sigma_zz with depth (fig. 4c). Needs Debian's python3-matplotlib, python3-h5py.
"""
import argparse
import os

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def attr(f, key):
    v = f.attrs[key]
    return v.decode() if isinstance(v, bytes) else v


def render(path, out_dir):
    with h5py.File(path, "r") as f:
        name = attr(f, "name")
        z = f["z"][...]
        xc = f["x_centres"][...]
        szz = f["sigma_zz"][...]
        bx = f["base/x"][...]
        bzz = f["base/sigma_zz"][...]
        bxz = f["base/sigma_xz"][...]
        mean = f["mean_sigma_zz"][...]
        wr = f["wall_shear_right"][...]
        wl = f["wall_shear_left"][...]
        rho_g = float(f.attrs["rho_g"])
        depth = float(f.attrs["depth"])
        coords = attr(f, "coordinates")
        drift = attr(f, "drift")
        balance = float(f.attrs["balance_error"])
    lat = "r" if coords == "axisymmetric" else "x"
    fig, ax = plt.subplots(1, 3, figsize=(13, 4.2), constrained_layout=True)
    # Field: pcolormesh on the depth-following grid (x varies with z); thin the levels.
    step = max(1, len(z) // 300)
    zz = np.repeat(z[::step, None], xc.shape[1], axis=1)
    m = ax[0].pcolormesh(xc[::step], zz, szz[::step], shading="gouraud", cmap="viridis",
                         rasterized=True)
    ax[0].plot(xc[::step, 0], z[::step], "w-", lw=0.8)
    ax[0].plot(xc[::step, -1], z[::step], "w-", lw=0.8)
    ax[0].invert_yaxis()
    ax[0].set_xlabel(f"{lat} / d_p")
    ax[0].set_ylabel("depth z / d_p")
    ax[0].set_title(f"{name}: sigma_zz")
    fig.colorbar(m, ax=ax[0], label="sigma_zz / (m_p g / d_p^2)")
    ax[1].plot(bx, bzz / (rho_g * depth), "k-", label="sigma_zz")
    ax[1].plot(bx, bxz / (rho_g * depth), "k--", label=f"sigma_{lat}z")
    ax[1].axhline(0, color="0.7", lw=0.5)
    ax[1].set_xlabel(f"{lat} / d_p")
    ax[1].set_ylabel("base stress / (rho g H)")
    ax[1].set_title(f"base profiles (H = {depth:.1f} d_p)")
    ax[1].legend()
    ax[2].plot(z, mean / (rho_g * depth), "k-", label="mean sigma_zz")
    ax[2].plot(z, z / depth, ":", color="0.5", label="hydrostatic rho g z")
    if np.isfinite(wr).any():
        ax[2].plot(z, wr / (rho_g * depth), "b--", label="wall shear (right/outer)")
    if np.isfinite(wl).any():
        ax[2].plot(z, wl / (rho_g * depth), "r--", label="wall shear (left)")
    ax[2].set_xlabel("depth z / d_p")
    ax[2].set_ylabel("stress / (rho g H)")
    ax[2].set_title(f"with depth; balance error {balance:.1e}")
    ax[2].legend(fontsize=8)
    fig.suptitle(drift, fontsize=9)
    os.makedirs(out_dir, exist_ok=True)
    png = os.path.join(out_dir, f"{name}.png")
    fig.savefig(png, dpi=80)
    plt.close(fig)
    print(f"wrote {png} ({os.path.getsize(png) // 1024} KiB)")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("files", nargs="+")
    p.add_argument("--out", default=".")
    a = p.parse_args()
    for path in a.files:
        render(path, a.out)


if __name__ == "__main__":
    main()
