#!/usr/bin/env python3
"""Figures of a `forceline pipeline` folder, written to DIR/figures/:

  force_lines.png          force lines (normal forces) with random-walk lines over them and
                           the mean free surface (paper fig. 2)
  drift.png                the folded drift profile u(x) with the fits of eqs. 2.7-2.9 (fig. 3)
  tractions.png            base sigma_zz and sigma_xz (sigma_rz), and the side-wall shear of a
                           silo: DEM with standard errors, random walks, closure (fig. 4)
  silo_stress.png          a silo's cross-section mean sigma_zz against depth: DEM, closure,
                           hydrostatic, and Janssen's form fitted to the DEM
  diffusivity.png          the variance of the random walks' lateral displacement against
                           depth, with the straight fit that gives D (Appendix E)
  force_lines_normal_total.png  force lines from normal vs total contact forces (fig. 9)
  static_state.png         realisation 0 coloured by the vertical force its grains receive
                           from the contacts below (a slice |y| < 1 through the axis in 3-D)
  flow_*.png               deposition flow and force lines at snapshot times (figs. 7, 8),
                           by scripts/plot_flow.py, when the analysis holds snapshots

usage: plot_pipeline.py DIR   (Debian: python3-matplotlib python3-h5py)
"""
import csv
import json
import os
import subprocess
import sys

import h5py
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from plot_analysis import draw_cubic  # noqa: E402

STRESS = r"$m_p g / d_p^2$"


def states(n):
    return f"{n} static state" + ("" if n == 1 else "s")


def read_csv(path):
    if not os.path.exists(path):
        return None
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) if r[k] != "" else np.nan for r in rows]) for k in rows[0]} if rows else None


def lines(f, group):
    out = []
    if group in f:
        for k in sorted(f[group], key=int):
            out.append(f[group][k][()])
    return out


def profile(f, name):
    if name not in f:
        return None
    g = f[name]
    c, v = g["coordinate"][()], g["value"][()]
    e = g["stderr"][()] if "stderr" in g else np.zeros_like(v)
    return c, v, e


def main():
    d = sys.argv[1]
    out = os.path.join(d, "figures")
    os.makedirs(out, exist_ok=True)
    a = h5py.File(os.path.join(d, "analysis.h5"), "r")
    axisym = bool(a.attrs["axisymmetric"])
    lat = "r / d_p" if axisym else "x / d_p"
    n_states = int(a.attrs["states"])
    surf = read_csv(os.path.join(d, "free_surface.csv"))
    fits = json.load(open(os.path.join(d, "drift_fits.json")))
    closure_dir = os.path.join(d, "closure")
    cbase = read_csv(os.path.join(closure_dir, "closure_base.csv"))
    cdepth = read_csv(os.path.join(closure_dir, "closure_depth.csv"))
    csum = read_summary(os.path.join(closure_dir, "closure_summary.csv"))
    made = []

    def save(fig, name):
        fig.tight_layout()
        path = os.path.join(out, name)
        fig.savefig(path, dpi=120, bbox_inches="tight")  # keeps a legend placed outside the axes
        plt.close(fig)
        made.append(path)

    def draw_surface(ax):
        if surf is None:
            return
        c, h = surf["coordinate"], surf["height"]
        ax.plot(c, h, color="tab:brown", lw=1.5, label="mean free surface")
        if not axisym:
            ax.plot(-c, h, color="tab:brown", lw=1.5)

    # fig. 2: force lines and random-walk lines
    fig, ax = plt.subplots(figsize=(7, 5))
    for k, xy in enumerate(lines(a, "lines/force")):
        ax.plot(xy[:, 0], xy[:, 1], color="0.25", lw=1, label="force lines (normal forces)" if k == 0 else None)
    for k, xy in enumerate(lines(a, "lines/random_walk")):
        ax.plot(xy[:, 0], xy[:, 1], "--", color="tab:blue", lw=1, label="random-walk lines" if k == 0 else None)
    draw_surface(ax)
    ax.set_xlabel(lat)
    ax.set_ylabel("height above the base / d_p")
    ax.set_aspect("equal")
    ax.set_title(f"force lines, {states(n_states)}")
    legend_outside(ax)
    save(fig, "force_lines.png")

    # fig. 3: drift and fits (piles: also u against s = r / R_z with the cubic, fig. 12e)
    cubic = a["drift/fits"].get("cubic") if "drift/fits" in a else None
    fig, axs = plt.subplots(1, 2 if cubic else 1, figsize=(11 if cubic else 6, 4), squeeze=False)
    ax = axs[0, 0]
    if cubic:
        draw_cubic(axs[0, 1], cubic, axisym)
    c = np.array(fits["profile"]["coordinate"], dtype=float)
    u = np.array(fits["profile"]["u"], dtype=float)
    fit_range = fits.get("fit_range")
    if fit_range and len(c):
        # --drift-range: the fits read only these bins; the others drawn hollow
        inside = (c >= fit_range[0]) & (c <= fit_range[1])
        ax.plot(c[inside], u[inside], "o", color="0.3", ms=4,
                label=f"random walks (depth-averaged), fitted on {fit_range[0]:g}..{fit_range[1]:g}")
        ax.plot(c[~inside], u[~inside], "o", mfc="none", color="0.3", ms=4, label="left out of the fits")
    else:
        ax.plot(c, u, "o", color="0.3", ms=4, label="random walks (depth-averaged)")
    # axisymmetric fits drawn from the axis, where a drift must vanish
    lo = 1e-3 if axisym else max(1e-3, np.nanmin(c)) if len(c) else 0
    cc = np.linspace(lo, np.nanmax(c), 200) if len(c) else np.array([])
    for form, ff in fits["fits"].items():
        p, R = ff["params"], ff["scale_R"]
        if form == "linear":
            y = p[0] * cc
            lab = f"linear: {p[0]:.3g} x"
        elif form == "sinh":
            y = p[0] * np.sinh(p[1] * cc)
            lab = f"sinh: {p[0]:.3g} sinh({p[1]:.3g} x)"
        elif form == "power":
            y = p[0] * (cc / R) ** p[1]
            lab = f"power: {p[0]:.3g} (x/{R:g})^{p[1]:.3g}"
        elif form == "cubic":
            # a function of s = r / R_z, not of r alone: drawn in its own panel
            continue
        elif form == "exponential":
            y = p[0] + p[1] * np.exp(p[2] * cc)
            lab = f"exp: {p[0]:.3g} + {p[1]:.3g} exp({p[2]:.3g} x)"
        elif form == "exponential_axis":
            y = p[0] * cc + p[1] * np.expm1(p[2] * cc)
            lab = f"exp, 0 on axis: {p[0]:.3g} x + {p[1]:.3g} (exp({p[2]:.3g} x) - 1)"
        else:
            continue
        chosen = form == fits["chosen"]
        ax.plot(cc, y, lw=2.2 if chosen else 1, label=lab + (" (closure)" if chosen else ""))
    ax.axhline(0, color="0.8", lw=0.8)
    ax.set_xlabel(lat)
    ax.set_ylabel(r"drift $u$ / ($d_p$ per $d_p$ of depth)")
    ax.set_title(f"drift; D_x = {fits['D_x']:.3f} d_p")
    ax.legend(fontsize=7)
    save(fig, "drift.png")

    # fig. 4: tractions
    wall = profile(a, "wall_shear")
    # a silo: the closure has side walls (a pile's wall columns are NaN). Frictionless walls
    # carry zero shear, and that zero, and the hydrostatic mean stress it gives, are shown
    silo = cdepth is not None and bool(np.any(np.isfinite(cdepth["wall_shear_right"])))
    has_wall = wall is not None and len(wall[0]) > 0 and (silo or np.nanmax(np.abs(wall[1])) > 0)
    ncol = 3 if has_wall else 2
    fig, axs = plt.subplots(1, ncol, figsize=(4.3 * ncol, 4))
    for ax, name, label in [(axs[0], "base_sigma_zz", r"base $\sigma_{zz}$"),
                            (axs[1], "base_sigma_xz", (r"base $\sigma_{rz}$" if axisym else r"base $\sigma_{xz}$")
                             + " (> 0 towards the axis)")]:
        p = profile(a, name)
        ax.errorbar(p[0], p[1], yerr=p[2], fmt="s", ms=3, color="0.3", label="DEM")
        if name == "base_sigma_zz":
            rw = profile(a, "base_sigma_zz_rw")
            ax.errorbar(rw[0], rw[1], yerr=rw[2], fmt="o", ms=3, mfc="none", color="tab:blue",
                        label="random walks")
        if cbase is not None:
            col = "sigma_zz" if name == "base_sigma_zz" else "sigma_xz"
            ax.plot(cbase["x"], cbase[col], color="tab:red", lw=1.8, label="closure")
            if not axisym:
                # both conventions are mirror-symmetric (sigma_xz > 0 where the base pushes
                # the grains towards the axis), so the left half is the mirror image
                ax.plot(-cbase["x"], cbase[col], color="tab:red", lw=1.8)
        ax.set_xlabel(lat)
        ax.set_ylabel(label + " / (" + STRESS + ")")
        ax.legend(fontsize=8)
    if has_wall:
        ax = axs[2]
        ax.errorbar(wall[0], wall[1], yerr=wall[2], fmt="s", ms=3, color="0.3", label="DEM")
        wr = profile(a, "wall_shear_rw")
        if wr is not None:
            ax.errorbar(wr[0], wr[1], yerr=wr[2], fmt="o", ms=3, mfc="none", color="tab:blue",
                        label="random walks")
        if cdepth is not None and csum is not None:
            H = csum["depth"]  # heights above the base = H - depth
            ax.plot(H - cdepth["z"], cdepth["wall_shear_right"], color="tab:red", lw=1.8, label="closure")
        ax.set_xlim(0, 1.05 * float(a.attrs["height"]))  # the filled height
        ax.set_xlabel("height above the base / d_p")
        ax.set_ylabel(r"wall $\sigma_{xz}$ / (" + STRESS + ")")
        ax.legend(fontsize=8)
    fig.suptitle(f"boundary tractions, {states(n_states)} (error bars: standard error)")
    save(fig, "tractions.png")

    # Appendix E: the walks' variance against depth and the fit whose slope / 2 is D
    if "diffusivity" in a:
        diffusivity(a["diffusivity"], n_states, save)

    # a silo: the cross-section mean sigma_zz against depth (Janssen-like saturation)
    mean = profile(a, "mean_sigma_zz")
    if has_wall and mean is not None and csum is not None:
        silo_stress(mean, cdepth, csum, float(a.attrs["height"]), n_states, save)

    # fig. 9: normal vs total force lines
    tpath = os.path.join(d, "analysis_total.h5")
    if os.path.exists(tpath):
        t = h5py.File(tpath, "r")
        fig, ax = plt.subplots(figsize=(7, 5))
        for k, xy in enumerate(lines(a, "lines/force")):
            ax.plot(xy[:, 0], xy[:, 1], color="0.2", lw=1, label="normal forces" if k == 0 else None)
        for k, xy in enumerate(lines(t, "lines/force")):
            ax.plot(xy[:, 0], xy[:, 1], ":", color="tab:orange", lw=1.4, label="total forces" if k == 0 else None)
        draw_surface(ax)
        ax.set_xlabel(lat)
        ax.set_ylabel("height above the base / d_p")
        ax.set_aspect("equal")
        ax.set_title("force lines from normal vs total contact forces")
        legend_outside(ax)
        save(fig, "force_lines_normal_total.png")

    # a static state coloured by the vertical force from the contacts below
    s0 = os.path.join(d, "realisation_00000", "state.h5")
    if os.path.exists(s0):
        static_state(s0, axisym, save)

    # figs. 7, 8: deposition flow, when the analysis has snapshots
    flow = os.path.join(os.path.dirname(os.path.abspath(__file__)), "plot_flow.py")
    if "flow" in a and os.path.exists(flow):
        subprocess.check_call([sys.executable, flow, os.path.join(d, "analysis.h5"), out])
    for p in made:
        print("wrote", p)


def read_summary(path):
    if not os.path.exists(path):
        return None
    with open(path) as f:
        return {r["key"]: float(r["value"]) for r in csv.DictReader(f)}


JANSSEN_MAX_LENGTH = 1e4  # d_p: the end of the fit's grid of lengths


def janssen_fit(depth, value, err):
    """Least-squares fit of Janssen's form sigma_inf (1 - exp(-depth / lam)) to the DEM's
    layer means, weighted by 1 / stderr^2 (a point without a positive error is left out; all
    points count equally when none has one): for each
    lam on a grid sigma_inf is linear, so the best (sigma_inf, lam) is found without scipy.
    Returns (sigma_inf, lam) or None with fewer than 3 points."""
    ok = np.isfinite(value) & (depth > 0)
    if ok.sum() < 3:
        return None
    dd, v = depth[ok], value[ok]
    e = err[ok] if err is not None else np.ones_like(v)
    w = np.where(np.isfinite(e) & (e > 0), 1.0 / np.maximum(e, 1e-12) ** 2, 0.0)
    if not np.any(w > 0):
        w = np.ones_like(v)
    best = None
    for lam in np.geomspace(0.5, JANSSEN_MAX_LENGTH, 4000):
        g = 1.0 - np.exp(-dd / lam)
        s_inf = np.sum(w * g * v) / np.sum(w * g * g)
        r = np.sum(w * (v - s_inf * g) ** 2)
        if best is None or r < best[0]:
            best = (r, s_inf, lam)
    return best[1], best[2]


def silo_stress(mean, cdepth, csum, fill_height, n_states, save):
    """The cross-section mean sigma_zz against depth below the mean surface: DEM (layer means
    with standard errors), the closure, the hydrostatic rho g depth, and Janssen's form fitted
    to the DEM."""
    H = float(csum["depth"]) if "depth" in csum else fill_height
    rho_g = float(csum["rho_g"]) if "rho_g" in csum else np.nan
    height, value, err = mean
    depth = H - height
    inside = depth > 0
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.errorbar(depth[inside], value[inside], yerr=err[inside], fmt="s", ms=3, color="0.3",
                label="DEM (layer mean)")
    if cdepth is not None:
        ax.plot(cdepth["z"], cdepth["mean_sigma_zz"], color="tab:red", lw=1.8, label="closure")
    dmax = max(H, float(np.nanmax(depth[inside])) if np.any(inside) else H)
    dz = np.linspace(0, dmax, 200)
    if np.isfinite(rho_g):
        ax.plot(dz, rho_g * dz, ":", color="0.5", label=r"hydrostatic $\rho g\,$depth")
    fit = janssen_fit(depth[inside], value[inside], err[inside])
    if fit is not None:
        s_inf, lam = fit
        if lam >= 0.999 * JANSSEN_MAX_LENGTH:
            # the best length is the grid's last: no saturation over this depth, the fit is a
            # straight line of slope s_inf / lam, and s_inf and lam alone mean nothing
            label = (f"Janssen fit: no saturation (length at the fit's limit, "
                     f"{JANSSEN_MAX_LENGTH:.0e}); slope {s_inf / lam:.3g}")
        else:
            label = rf"Janssen fit: {s_inf:.3g} (1 - exp(-depth / {lam:.3g}))"
        ax.plot(dz, s_inf * (1 - np.exp(-dz / lam)), "--", color="tab:green", label=label)
    top = np.nanmax(value[inside]) if np.any(inside) else 1.0
    ax.set_ylim(0, 1.5 * top)
    ax.set_xlim(0, dmax)
    ax.set_xlabel("depth below the mean surface / d_p")
    ax.set_ylabel(r"cross-section mean $\sigma_{zz}$ / (" + STRESS + ")")
    ax.set_title(f"silo: mean vertical stress, {states(n_states)} (error bars: standard error)",
                 fontsize=10)
    ax.legend(fontsize=8, loc="upper left")
    save(fig, "silo_stress.png")


PAPER_D = 1.41  # d_p, the paper's Appendix E


def diffusivity(g, n_states, save):
    depth, lo, hi = g["depth"][()], float(g.attrs["fit_lo"]), float(g.attrs["fit_hi"])
    # (an analysis of before 2026-12-20 has no groups: a depth no group reached has variance 0)
    groups = g["groups"][()] if "groups" in g else (g["var_x"][()] > 0).astype(int)
    have = groups > 0
    if not have.any():
        return
    fig, ax = plt.subplots(figsize=(6, 4.2))
    comps = [("x", "tab:blue")]
    if np.nanmax(np.abs(g["var_y"][()][have])) > 0:  # 2-D walks have no y
        comps.append(("y", "tab:green"))
    for axis, colour in comps:
        var, D = g["var_" + axis][()], float(g.attrs["D_" + axis])
        ax.plot(depth[have], var[have], "o", ms=3, color=colour, label=f"variance in {axis}")
        fit = have & (depth >= lo) & (depth <= hi)
        if fit.sum() >= 2:
            slope, icpt = np.polyfit(depth[fit], var[fit], 1)
            if not np.isclose(slope / 2, D, rtol=1e-6, atol=1e-12):
                print(f"plot_pipeline: warning: the refitted D_{axis} {slope / 2:.6g} is not the "
                      f"analysis' {D:.6g}", file=sys.stderr)
            zz = np.array([lo, hi])
            ax.plot(zz, icpt + slope * zz, color=colour, lw=2,
                    label=f"fit over {lo:.3g}-{hi:.3g}: D_{axis} = {D:.3f} $d_p$")
    dd = depth[have]
    ax.plot(dd, 2 * PAPER_D * dd, ":", color="0.5",
            label=f"slope of the paper's D = {PAPER_D} $d_p$")
    ax.set_xlabel("depth below the walks' start / d_p")
    ax.set_ylabel(r"variance of the lateral displacement / $d_p^2$")
    ax.set_title(f"diffusivity of the random walks, {states(n_states)}")
    ax.legend(fontsize=8)
    save(fig, "diffusivity.png")


def legend_outside(ax):
    """Puts the legend outside the axes, where it hides no line and no tick label: beside
    them for a tall container (a silo: the drawn region more than 1.5 times as tall as
    wide), below the x label for a wide one (a pile, whose lines reach the top corners)."""
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    if abs(y1 - y0) > 1.5 * abs(x1 - x0):
        ax.figure.set_size_inches(6, 7)
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.04, 1.0), borderaxespad=0)
    else:
        # an equal-aspect pile is a strip: size the figure to it, and put the legend 0.5 in
        # below the axes (under the x label), whatever the strip's height
        fig = ax.figure
        aspect = abs(y1 - y0) / abs(x1 - x0)
        if aspect < 0.5:
            fig.set_size_inches(9, 9 * aspect + 2.2)
        ax.apply_aspect()
        height_in = ax.get_position().height * fig.get_size_inches()[1]
        ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.5 / height_in),
                  ncol=3, frameon=False)


def static_state(path, axisym, save):
    s = h5py.File(path, "r")
    p = s["particles"]
    x, y, z, r = p["x"][()], p["y"][()], p["z"][()], p["radius"][()]
    frozen = (p["flags"][()] & 1) != 0
    c = s["contacts"]
    i, j = c["i_index"][()], c["j_index"][()]
    f = c["fn"][()] + c["ft"][()]
    nrm = c["normal"][()]
    up = np.zeros(len(x))
    pair = j >= 0
    ii, jj, fz = i[pair], j[pair], f[pair, 2]
    below = z[jj] < z[ii]  # force on i from a partner below it, and on j from i below it
    np.add.at(up, ii[below], fz[below])
    np.add.at(up, jj[~below], -fz[~below])
    wall = ~pair
    wb = nrm[wall, 2] > 0  # the wall's contact point is below the centre
    np.add.at(up, i[wall][wb], f[wall][wb, 2])
    sel = np.ones(len(x), bool) if s.attrs["dimension"] == 2 else np.abs(y - (0 if axisym else np.median(y))) < 1.0
    tall = np.ptp(z[sel]) > 1.5 * np.ptp(x[sel])  # a silo: a portrait figure
    fig, ax = plt.subplots(figsize=(6, 8) if tall else (8, 4.5))
    circles = [Circle((x[k], z[k]), r[k]) for k in np.nonzero(sel & ~frozen)[0]]
    pc = PatchCollection(circles, cmap="viridis", linewidths=0)
    pc.set_array(up[sel & ~frozen])
    ax.add_collection(pc)
    fz_circles = [Circle((x[k], z[k]), r[k]) for k in np.nonzero(sel & frozen)[0]]
    ax.add_collection(PatchCollection(fz_circles, facecolor="0.75", linewidths=0))
    ax.set_xlim(x[sel].min() - 1, x[sel].max() + 1)
    # up to the grains' top: a silo's bumpy walls reach far above its fill
    top = z[sel & ~frozen].max() if np.any(sel & ~frozen) else z[sel].max()
    ax.set_ylim(z[sel].min() - 1, top + 3)
    ax.set_aspect("equal")
    ax.set_xlabel("x / d_p")
    ax.set_ylabel("z / d_p")
    fig.colorbar(pc, ax=ax, label=r"vertical force from contacts below / $m_p g$", shrink=0.8)
    ax.set_title("realisation 0" + ("" if s.attrs["dimension"] == 2 else ", slice |y| < 1")
                 + (";\n" if tall else "; ") + "frozen base and walls grey (ParaView: state.xdmf)")
    save(fig, "static_state.png")


if __name__ == "__main__":
    main()
