#!/usr/bin/env python3
"""Writes the experiment files of every case of SPEC section 4 (paper Appendix A), at paper
scale (for clusters) and as quick variants that finish in minutes on 2 cores.

Quick variants scale the geometry (R, L_d, R_d, H_d, W, H) by `scale`, keeping grain size,
solid fractions and R_d >= 2.5 d_p; the factor is written into each file. Regenerate with
    python3 examples/make_examples.py
"""
import json
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))
MODEL = {"contact": {"law": "hooke", "kn": 2e5, "gamma_n": 50, "gamma_t": 0, "mu": 0.5},
         "dt": 1e-4, "skin": 0.1}


def pile(name, dim, scale, method, seed=1):
    """Pile on a raised bumpy disk of radius R = 90 scale; grains falling off are deleted."""
    R = 90 * scale
    if dim == 3:
        if method == "funnel":  # cylinder L_d = 60, R_d = 7, phi 0.1, H_d = 50
            Ld, Rd, Hd, frac = 60 * scale, max(7 * scale, 2.5), 50 * scale, 0.1
        else:                   # rained: L_d = 10, R_d = R, phi 0.01, H_d = 90
            Ld, Rd, Hd, frac = 10 * scale, R, 90 * scale, 0.01
        region = {"shape": "cylinder", "centre": [0, 0], "radius": Rd, "z": [Hd, Hd + Ld]}
        half = R + 2
        box = {"lo": [-half, -half, -2], "hi": [half, half, Hd + Ld + 2]}
        count = int(2e6 * scale ** 3)  # a cap only: pouring stops on level-off (most rained grains roll off the rim)
    else:
        if method == "funnel":  # thin cuboid L_d = 50, W_d = 10, area 0.2, H_d = 50
            Ld, Wd, Hd = 50 * scale, max(10 * scale, 5.0), 50 * scale
        else:                   # rained: L_d = 50, W_d = 2R, H_d = 60
            Ld, Wd, Hd = 50 * scale, 2 * R, 60 * scale
        frac = 0.2
        region = {"shape": "cuboid", "x": [-Wd / 2, Wd / 2], "z": [Hd, Hd + Ld]}
        box = {"lo": [-R - 2, -1, -2], "hi": [R + 2, 1, Hd + Ld + 2]}
        count = int(20000 * scale ** 2)  # a cap: pouring stops when the pile levels off
    e = {"name": name, "geometry": "pile", "dimension": dim, "scale": scale, "seed": seed,
         **MODEL, "box": box,
         "bumpy_base": ({"top": 0.0, "x": [-R, R], "y": [-R, R], "disk_radius": R} if dim == 3
                        else {"top": 0.0, "x": [-R, R]}),
         "deposition": {"region": region, "solid_fraction": frac, "diameter": [0.8, 1.2],
                        "count": count, "level_off": {"window": 20.0, "growth": 0.01,
                                                           "start": 100.0}},
         "deletion": {"radius": R, "z_below": -1.0},
         "stop": {"threshold": 1e-10, "window": 1.0, "max_time": 3000.0 * max(scale, 0.3)},
         "axis": [0, 0]}
    if dim == 3:
        e["box"]["periodic"] = [False, False, False]
    if dim == 2 and scale < 1:  # deposition flow and force-line evolution (figs. 7, 8)
        e["snapshots"] = {"every": 20.0}
    return e


def silo(name, dim, W, H, walls, P=25.0, scale=1.0, seed=1):
    """Rectangular (3-D, periodic in y with period P) or 2-D slot silo of width W filled by
    raining to height H; walls 'bumpy' (frozen spheres, frictional) or 'smooth' (flat,
    frictionless). The reference planes are x = +-W/2 (the spheres' inner surface)."""
    if dim == 3:
        Ld, Wd, Hd, frac = 100 * scale, W - 3, 300 * scale, 0.01
        count = int(W * P * H * 0.6 / (math.pi / 6))
        box = {"lo": [-W / 2 - 2, 0, -2], "hi": [W / 2 + 2, P, Hd + Ld + 2],
               "periodic": [False, True, False]}
        region = {"shape": "cuboid", "x": [-Wd / 2, Wd / 2], "y": [0, P], "z": [Hd, Hd + Ld]}
    else:
        Ld, Wd, Hd, frac = 50, W - 3, H + 10, 0.2
        count = int(W * H * 0.82 / (math.pi / 4))
        box = {"lo": [-W / 2 - 2, -1, -2], "hi": [W / 2 + 2, 1, Hd + Ld + 2]}
        region = {"shape": "cuboid", "x": [-Wd / 2, Wd / 2], "z": [Hd, Hd + Ld]}
    e = {"name": name, "geometry": "silo", "dimension": dim, "scale": scale, "seed": seed,
         **MODEL, "box": box,
         "bumpy_base": {"top": 0.0, "x": [-W / 2, W / 2]},
         "deposition": {"region": region, "solid_fraction": frac, "diameter": [0.8, 1.2],
                        "count": count},
         "stop": {"threshold": 1e-10, "window": 1.0, "max_time": 4000.0}}
    if walls == "bumpy":
        zmax = Hd + Ld
        e["bumpy_side_walls"] = [{"inner": -W / 2, "side": -1, "z": [0, zmax]},
                                 {"inner": W / 2, "side": 1, "z": [0, zmax]}]
        if dim == 3:
            for w in e["bumpy_side_walls"]:
                w["y"] = [0, P]
    else:
        e["walls"] = [{"type": "plane", "name": "left", "axis": "x", "position": -W / 2, "mu": 0.0},
                      {"type": "plane", "name": "right", "axis": "x", "position": W / 2, "mu": 0.0}]
    return e


def peripheral(name, scale, seed=1):
    """Cylindrical silo R = 40 filled by raining into the annulus R_i = 30 .. R, then the
    inner tube is lifted at 0.8 sqrt(g d_p) (SPEC section 3). H = 52 at the periphery.

    The count is what the final state holds: the whole cylinder up to H at the wall under a
    free surface sloping inwards at the paper's 23 deg, V = pi R^2 (H - R tan(23) / 3), at
    packing 0.6 with the mean grain volume of diameters uniform in 0.8..1.2 (0.5445, not
    pi/6). Before the lift all of it stands in the annulus, loosely packed against two walls
    (0.53 measured at scale 1/4; 0.5 taken), so the rain region starts above that column: a region
    inside the column blocks the rain short of the count (a run of an earlier version of
    this file stalled at 2068-2081 of 2354 grains with the annulus full to the region)."""
    R, Ri, H = 40 * scale, 30 * scale, 52 * scale
    grain_volume = (1.2 ** 4 - 0.8 ** 4) / (4 * 0.4) * math.pi / 6
    final_vol = math.pi * R * R * (H - R * math.tan(math.radians(23)) / 3)
    count = int(final_vol * 0.6 / grain_volume)
    column = count * grain_volume / (0.5 * math.pi * (R * R - Ri * Ri))
    Hd = column + 10 * scale
    Ld = 40 * scale
    # the disk reaches half a diameter past the outer wall, so the lattice is whole inside
    # it: clipped at r = R it left holes at the rim that grains fell through
    disk = R + 0.5
    return {"name": name, "geometry": "cylindrical_silo", "dimension": 3, "scale": scale,
            "seed": seed, **MODEL,
            "box": {"lo": [-R - 2, -R - 2, -2], "hi": [R + 2, R + 2, Hd + Ld + 2 * H + 4]},
            "walls": [{"type": "cylinder", "name": "outer", "radius": R, "mu": 0.5},
                      {"type": "cylinder", "name": "tube", "radius": Ri, "zlo": 0.0,
                       "zhi": Hd + Ld, "mu": 0.5}],
            "bumpy_base": {"top": 0.0, "x": [-disk - 0.5, disk + 0.5],
                           "y": [-disk - 0.5, disk + 0.5], "disk_radius": disk},
            "deposition": {"region": {"shape": "annulus", "centre": [0, 0],
                                      "inner_radius": Ri + 0.6, "radius": R - 0.6,
                                      "z": [Hd, Hd + Ld]},
                           "solid_fraction": 0.01, "diameter": [0.8, 1.2], "count": count},
            "stages": [{"lift": {"wall": "tube", "velocity": 0.8}}],
            "stop": {"threshold": 1e-10, "window": 1.0, "max_time": 4000.0},
            "axis": [0, 0]}


CASES = [
    # quick variants, numbered from the smallest
    ("01_2d_funnel_pile_quick", pile("2d_funnel_pile_quick", 2, 1 / 3, "funnel")),
    ("02_2d_rained_pile_quick", pile("2d_rained_pile_quick", 2, 1 / 3, "rained")),
    ("03_3d_peripheral_silo_quick", peripheral("peripheral_silo_quick", 0.25)),
    ("04_2d_silo_bumpy_W20_quick", silo("2d_silo_bumpy_W20_quick", 2, 20, 100, "bumpy", scale=0.5)),
    ("05_2d_silo_smooth_W20_quick", silo("2d_silo_smooth_W20_quick", 2, 20, 100, "smooth", scale=0.5)),
    ("06_3d_rained_pile_quick", pile("3d_rained_pile_quick", 3, 20 / 90, "rained")),
    ("07_3d_funnel_pile_quick", pile("3d_funnel_pile_quick", 3, 20 / 90, "funnel")),
    ("08_3d_silo_bumpy_quick", silo("3d_silo_bumpy_quick", 3, 10, 65, "bumpy", P=12.5, scale=0.25)),
    ("09_2d_silo_bumpy_W40_quick", silo("2d_silo_bumpy_W40_quick", 2, 40, 200, "bumpy", scale=0.5)),
    # paper scale (clusters)
    ("11_2d_funnel_pile_paper", pile("2d_funnel_pile", 2, 1.0, "funnel")),
    ("12_2d_rained_pile_paper", pile("2d_rained_pile", 2, 1.0, "rained")),
    ("13_2d_silo_bumpy_W20_paper", silo("2d_silo_bumpy_W20", 2, 20, 200, "bumpy")),
    ("14_2d_silo_smooth_W20_paper", silo("2d_silo_smooth_W20", 2, 20, 200, "smooth")),
    ("15_2d_silo_bumpy_W140_paper", silo("2d_silo_bumpy_W140", 2, 140, 1425, "bumpy")),
    ("16_3d_funnel_pile_paper", pile("3d_funnel_pile", 3, 1.0, "funnel")),
    ("17_3d_rained_pile_paper", pile("3d_rained_pile", 3, 1.0, "rained")),
    ("18_3d_silo_bumpy_paper", silo("3d_silo_bumpy", 3, 20, 260, "bumpy")),
    ("19_3d_silo_smooth_paper", silo("3d_silo_smooth", 3, 20, 260, "smooth")),
    ("20_3d_peripheral_silo_paper", peripheral("peripheral_silo", 1.0)),
]

# The forceline-LAMMPS comparison of the two 3-D deposition methods (docs/DEPOSITION.md):
# R = 10, small enough that both codes reach the static state of both piles in minutes
# (scripts/lammps_pile.py writes the LAMMPS input from these files).
# The rained pile at this size spends its first ~100-200 time units on a nearly bare base
# (the retained count hovers at ~50 while grains roll off the rim), so its level-off test
# starts at t = 300 and the count cap is raised so that the level-off, not the cap, ends
# pouring.
def cross_check_rained():
    e = pile("3d_rained_pile_R10", 3, 10 / 90, "rained")
    e["deposition"]["count"] = 20000
    e["deposition"]["level_off"]["start"] = 300.0
    return e


CROSS_CHECK = [
    ("lammps/3d_rained_pile_R10", cross_check_rained()),
    ("lammps/3d_funnel_pile_R10", pile("3d_funnel_pile_R10", 3, 10 / 90, "funnel")),
]

if __name__ == "__main__":
    for fname, e in CASES + CROSS_CHECK:
        with open(os.path.join(HERE, fname + ".json"), "w") as f:
            json.dump(e, f, indent=1)
            f.write("\n")
        print(fname)
