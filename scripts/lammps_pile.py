#!/usr/bin/env python3
"""LAMMPS input equivalent to a forceline 3-D pile experiment (bumpy disk base, cylinder
deposition region, deletion off the rim), for the comparison in docs/DEPOSITION.md.

    python3 scripts/lammps_pile.py examples/06_3d_rained_pile_quick.json --dir /tmp/run
    cd /tmp/run && nice -n 10 lmp -in in.pile -log lammps.log
    forceline measure lammps_final.dump --experiment examples/06_3d_rained_pile_quick.json

Writes DIR/base.data (the frozen bumpy base, type 2, generated exactly as
core::add_bumpy_base: rows along x spaced d, rows along y spaced d sqrt(3)/2 from y0 + d/2,
odd rows shifted by d/2, centres at z = top - d/2, kept when sqrt(x^2 + y^2) <= R; %.17g)
and DIR/in.pile (units lj, boundary f f f, the experiment's box and contact law,
`fix freeze` on the base, `fix nve/sphere` + `fix gravity` on the grains, `fix pour` into the
same cylinder, `fix evaporate` off the rim, a run loop with the level-off and the static
stop), ending with `write_dump ... lammps_final.dump` at 17 digits; snapshot.STEP.dump
every --snapshot-every time units lets a run cut short be measured too.

What differs from forceline's protocol (SPEC section 4), and cannot be made the same with
stock LAMMPS commands:
  * Insertion schedule. forceline refills the region when it has drained (no grain centre
    left in it) and releases the new grains at rest. fix pour inserts a batch every
    nfreq = (fall time of a grain from the top to the bottom of the region) steps, on its
    own clock, with heights biased towards the top (h = hi - u^2 (hi - lo)) and each grain
    given the velocity it would have had falling from the region's top
    (v_z = -sqrt(2 g (hi - z))). The stream is continuous rather than in drained batches.
    Every grain then lands as if dropped from the region's top: in a tall region (the
    funnel, L_d = 16.7) that is much more energy than forceline's release at rest from a
    uniform height. --release-at-rest ends a run on every insertion step and sets the new
    batch at rest (`velocity ... set 0 0 0`, after one half-kick of gravity).
  * Solid fraction. fix pour sizes a batch as vol * V_region / V(r_max) for `diam range`;
    forceline places grains until their volume is solid_fraction * V_region. The `vol`
    given to fix pour is therefore solid_fraction * r_max^3 / <r^3> (d uniform in
    [dmin, dmax]) so that the mean placed volume is the same.
  * Placement inside the region: forceline keeps each sphere wholly inside (centre at least
    r from every face, heights uniform); fix pour puts centres anywhere in the cylinder, so
    spheres may stick out by up to r (for the rained pile, R_d = R: a few more grains land
    just inside the rim and roll off).
  * Overlap-free placement: fix pour tests new grains against each other and against grains
    within the insertion slab, with at most 50 attempts per grain (a warning, not a refill,
    when a batch falls short); forceline tests against every grain near the region.
  * Random numbers: LAMMPS' Park-Miller streams, so the realisation differs grain by grain;
    only statistics (N, phi, Z, angle of repose) are comparable.
  * Checks. Deletion (fix evaporate every check interval, default 100 steps), the static
    window (a 0/1 indicator sampled every check interval and averaged over the last
    window/check + 1 samples by fix ave/time; fix halt stops the run when the average is 0)
    follow forceline's check points. The level-off test (retained count grows by less than
    `growth` over `window`) runs between `run` chunks of 1 time unit, so it falls on the
    same times as forceline's (multiples of the window) only when the window is a whole
    number of time units; pouring is then stopped with `unfix`. On a bare base the retained
    count can fall for a while (grains bounce and roll off the rim before a heap holds
    them), which ends pouring long before the pile has formed: the test starts at the
    experiment's `level_off/start` (forceline's rule), or at --level-start T if given.
  * The chunks are `run N pre no`, so they continue one another without LAMMPS' setup
    (which would also make fix pour insert a batch at the start of every run command);
    only the run after `unfix pour` does the setup force call (no shear-history update).
  * `neigh_modify exclude type 2 2`: base-base pairs (touching in the close-packed
    monolayer) are kept out of the neighbour list, as forceline never makes them contacts
    (it makes LAMMPS about 4x faster here while the pile is small).
  * Atom sorting is left on (it only reorders memory; it matters for bitwise comparisons,
    not for this statistical one).
"""
import argparse
import json
import math
import os


def bumpy_disk(base):
    """Centres of the frozen base spheres, in the order and arithmetic of add_bumpy_base."""
    d = float(base.get("diameter", 1.0))
    r = 0.5 * d
    top = float(base.get("top", 0.0))
    x0, x1 = (float(v) for v in base["x"])
    y0, y1 = (float(v) for v in base["y"])
    R = float(base.get("disk_radius", 0.0))
    z = top - r
    row = d * math.sqrt(3.0) / 2
    out = []
    k = 0
    y = y0 + r
    while y <= y1 - r + 1e-12:
        x = x0 + r + (r if k % 2 else 0.0)
        while x <= x1 - r + 1e-12:
            if not (R > 0 and math.hypot(x, y) > R):
                out.append((x, y, z, d))
            x += d
        y += row
        k += 1
    return out


def g17(v):
    return "%.17g" % v


def write_inputs(e, outdir, seed=None, level_start=None, release_at_rest=False, snapshot_every=50.0):
    if e.get("geometry") != "pile" or int(e.get("dimension", 3)) != 3:
        raise SystemExit("lammps_pile.py: only 3-D piles (geometry 'pile', dimension 3)")
    dep = e["deposition"]
    reg = dep["region"]
    if reg.get("shape") != "cylinder":
        raise SystemExit("lammps_pile.py: the deposition region must be a cylinder")
    base = e["bumpy_base"]
    box = e["box"]
    c = e.get("contact", {})
    law = c.get("law", "hooke")
    kn = float(c.get("kn", 2e5))
    kt = float(c.get("kt", 2.0 / 7.0 * kn))
    gn = float(c.get("gamma_n", 50.0))
    gt = float(c.get("gamma_t", 0.0))
    mu = float(c.get("mu", 0.5))
    dt = float(e.get("dt", 1e-4))
    skin = float(e.get("skin", 0.1))
    stop = e.get("stop", {})
    thr = float(stop.get("threshold", 1e-10))
    window = float(stop.get("window", 1.0))
    max_time = float(stop.get("max_time", 1000.0))
    check = float(stop.get("check_interval", 0.01))
    dmin, dmax = (float(v) for v in dep.get("diameter", [0.8, 1.2]))
    phi = float(dep["solid_fraction"])
    count = int(dep["count"])
    level = dep.get("level_off")
    dele = e.get("deletion")
    seed = int(seed if seed is not None else e.get("seed", 1))
    os.makedirs(outdir, exist_ok=True)

    # frozen base, type 2, mass d^3 (density 6/pi)
    atoms = bumpy_disk(base)
    rho = 6.0 / math.pi
    with open(os.path.join(outdir, "base.data"), "w") as f:
        f.write("forceline bumpy base of %s (scripts/lammps_pile.py)\n\n" % e.get("name", "?"))
        f.write("%d atoms\n2 atom types\n\n" % len(atoms))
        for a, name in enumerate("xyz"):
            f.write("%s %s %slo %shi\n" % (g17(box["lo"][a]), g17(box["hi"][a]), name, name))
        f.write("\nAtoms # sphere\n\n")
        for i, (x, y, z, d) in enumerate(atoms, 1):
            f.write("%d 2 %s %s %s %s %s\n" % (i, g17(d), g17(rho), g17(x), g17(y), g17(z)))

    # fix pour sizes batches with the largest radius (V(r_max)); forceline with the mean volume
    mean_d3 = (dmax ** 4 - dmin ** 4) / (4 * (dmax - dmin)) if dmax > dmin else dmin ** 3
    vol = phi * dmax ** 3 / mean_d3
    steps_chunk = max(1, round(1.0 / dt))
    chunk_time = steps_chunk * dt
    nchunks = int(math.ceil(max_time / chunk_time - 1e-9))
    ncheck = max(1, round(check / dt))
    nwin = int(round(window / check)) + 1  # forceline: t - t0 >= window over checks
    cx, cy = (float(v) for v in reg.get("centre", [0, 0]))
    z0, z1 = (float(v) for v in reg["z"])
    if law == "hooke":
        pstyle = "gran/hooke/history"
    elif law == "hertz":
        pstyle = "gran/hertz/history"
    else:
        raise SystemExit("lammps_pile.py: unknown contact law " + law)
    kt_s = "NULL" if abs(kt - 2.0 / 7.0 * kn) <= 1e-12 * kn else g17(kt)
    if gt > 0:
        gt_s, damp = g17(gt), 1
    else:
        gt_s, damp = "NULL", 0

    L = []
    w = L.append
    w("# %s: LAMMPS equivalent written by scripts/lammps_pile.py" % e.get("name", "?"))
    w("# see the docstring of lammps_pile.py for what differs from forceline's protocol")
    w("units lj")
    w("atom_style sphere")
    w("dimension 3")
    w("boundary f f f")
    w("comm_modify vel yes")
    w("read_data base.data")
    w("group base type 2")
    w("group mobile type 1")
    w("pair_style %s %s %s %s %s %s %d" % (pstyle, g17(kn), kt_s, g17(gn), gt_s, g17(mu), damp))
    w("pair_coeff * *")
    w("neighbor %s bin" % g17(skin))
    w("neigh_modify delay 0 every 1 check yes")
    # frozen-frozen pairs are never contacts (forceline skips them too): keep them out of the list
    w("neigh_modify exclude type 2 2")
    w("timestep %s" % g17(dt))
    w("fix freeze base freeze")
    w("fix integ mobile nve/sphere")
    w("fix grav mobile gravity 1.0 vector 0 0 -1")
    w("region ins cylinder z %s %s %s %s %s side in units box"
      % (g17(cx), g17(cy), g17(float(reg["radius"])), g17(z0), g17(z1)))
    # vol = phi r_max^3/<r^3>: the same mean placed volume as forceline's solid fraction
    # 200 attempts per grain, as forceline's Depositor (fix pour's default is 50)
    w("fix pour mobile pour %d 1 %d region ins vol %s 200 diam range %s %s dens %s %s"
      % (count, seed, g17(vol), g17(dmin), g17(dmax), g17(rho), g17(rho)))
    if dele:
        parts = []
        if "radius" in dele:
            dc = dele.get("centre", [0, 0])
            w("region offdisk cylinder z %s %s %s INF INF side out units box"
              % (g17(float(dc[0])), g17(float(dc[1])), g17(float(dele["radius"]))))
            parts.append("offdisk")
        if "z_below" in dele:
            w("region below block INF INF INF INF INF %s units box" % g17(float(dele["z_below"])))
            parts.append("below")
        if len(parts) == 2:
            w("region gone union 2 offdisk below")
            gone = "gone"
        else:
            gone = parts[0]
        w("fix evap mobile evaporate %d 1000000000 %s %d" % (ncheck, gone, seed + 1))
        removed = "f_evap"
    else:
        removed = "0"
    w("compute ktr mobile ke")
    w("compute krot mobile erotate/sphere")
    w("variable nmob equal count(mobile)")
    w("variable inserted equal v_nmob+%s" % removed)
    w("variable keper equal (c_ktr+c_krot)/(v_nmob+(v_nmob==0))")
    w("variable pouring equal 1")
    w("variable lastcount equal 0")
    # 1 while not static-eligible: KE above threshold, no grains, or still inserting
    w('variable above equal "(v_keper >= %s) || (v_nmob == 0) || (v_pouring > 0 && v_inserted < %d)"'
      % (g17(thr), count))
    w("fix win all ave/time %d 1 %d v_above ave window %d" % (ncheck, ncheck, nwin))
    w('variable stop equal "f_win == 0"')
    w("fix halt all halt %d v_stop == 1 error continue" % ncheck)
    if snapshot_every > 0:
        # partial states of a long run, each measurable with `forceline measure`
        w("dump snap all custom %d snapshot.*.dump id type x y z vx vy vz omegax omegay omegaz "
          "radius mass" % max(1, round(snapshot_every / dt)))
        w("dump_modify snap format float %.17g")
    w("thermo_style custom step time v_nmob v_inserted v_keper f_win cpu")
    w("thermo_modify lost ignore norm no flush yes")
    w("thermo %d" % steps_chunk)
    if level:
        lw_steps = int(round(float(level["window"]) / dt))
        growth = float(level.get("growth", 0.01))
        # no level-off test before level_start (forceline: deposition/level_off/start)
        if level_start is None:
            level_start = float(level.get("start", 0.0))
        start_steps = int(round(level_start / dt))
        w('variable leveldue equal "(v_pouring > 0) && ((step %% %d) == 0) && (step >= %d)"'
          % (lw_steps, start_steps))
        w('variable levelled equal "(v_lastcount > 0) && (v_nmob < v_lastcount*%s)"' % g17(1 + growth))
    # `pre no`: no setup between chunks, so the chunks run as one run (a setup would make
    # fix pour insert a batch at the first step of every run command); the run after an
    # `unfix` needs the setup (pre yes)
    w("variable pre string yes")
    checks = []
    checks.append('if "${stop} == 1" then "jump SELF done"')
    checks.append('if "${pouring} > 0 && ${inserted} >= %d" then "variable pouring equal 0" '
                  '"print \'POURED all %d at step $(step)\'"' % (count, count))
    if level:
        checks.append('if "${leveldue} == 1 && ${levelled} == 1" then "unfix pour" '
                      '"variable pre string yes" "variable pouring equal 0" '
                      '"print \'LEVELLED at step $(step): retained ${nmob}, was ${lastcount}\'"')
        checks.append('if "${leveldue} == 1" then "variable lastcount equal ${nmob}"')
    if not release_at_rest:
        w("variable chunk loop %d" % nchunks)
        w("label chunkloop")
        w("run %d pre ${pre} post no" % steps_chunk)
        w("variable pre string no")
        for c in checks:
            w(c)
        w("next chunk")
        w("jump SELF chunkloop")
    else:
        # fix pour's batches fall on steps 1 + k nfreq, nfreq = round(sqrt(2 (hi - lo) / g) / dt)
        # (vz = 0, rate 0); runs end on those steps too, and the new grains are set at rest
        nfreq = int(math.sqrt(2.0 * (z1 - z0)) / dt + 0.5)
        w("# release at rest: fix pour inserts every %d steps (see its 'Particle insertion' line)"
          % nfreq)
        w("compute pid all property/atom id")
        w("compute idmax all reduce max c_pid")
        w("thermo_style custom step time v_nmob v_inserted v_keper f_win c_idmax cpu")
        w("thermo_modify lost ignore norm no flush yes")
        w("variable lastid equal %d" % len(atoms))
        w("variable isnew atom id>v_lastid")
        w('variable nextins equal "1 + (floor((step - 1) / %d) + 1) * %d"' % (nfreq, nfreq))
        w('variable nextchunk equal "(floor(step / %d) + 1) * %d"' % (steps_chunk, steps_chunk))
        w('variable target equal "(v_pouring > 0) * (v_nextins + v_nextchunk - abs(v_nextins - '
          'v_nextchunk)) / 2 + (v_pouring == 0) * v_nextchunk"')
        w('variable atins equal "(v_pouring > 0) && (((step - 1) %% %d) == 0)"' % nfreq)
        w("label chunkloop")
        w('if "$(step) >= %d" then "jump SELF timeout"' % (nchunks * steps_chunk))
        w("run ${target} upto pre ${pre} post no")
        w("variable pre string no")
        w('if "${atins} == 1" then "group new variable isnew" "velocity new set 0 0 0" '
          '"group new delete" "variable lastid equal $(c_idmax)"')
        for c in checks:
            w(c)
        w("jump SELF chunkloop")
        w("label timeout")
    w('print "NOT STATIC: time limit %s reached at step $(step)"' % g17(max_time))
    w("jump SELF final")
    w("label done")
    w('print "STATIC at step $(step) time $(time): KE per mobile grain below %s for %s time units"'
      % (g17(thr), g17(window)))
    w("label final")
    w('print "FINAL step $(step) retained ${nmob} inserted ${inserted}"')
    w("write_dump all custom lammps_final.dump id type x y z vx vy vz omegax omegay omegaz "
      "radius mass fx fy fz modify format float %.17g")
    with open(os.path.join(outdir, "in.pile"), "w") as f:
        f.write("\n".join(L) + "\n")
    return len(atoms)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("experiment")
    ap.add_argument("--dir", default=".", help="where to write in.pile and base.data")
    ap.add_argument("--seed", type=int, default=None, help="fix pour seed (default: experiment's)")
    ap.add_argument("--level-start", type=float, default=None,
                    help="no level-off test before this time (default: the experiment's "
                         "deposition/level_off/start, as forceline); "
                         "the first count is taken then, the first test one window later")
    ap.add_argument("--release-at-rest", action="store_true",
                    help="set each fix pour batch at rest right after its insertion, as forceline "
                         "releases its fills (fix pour gives the velocity of a fall from the top)")
    ap.add_argument("--snapshot-every", type=float, default=50.0,
                    help="dump a snapshot.STEP.dump every this many time units (0: none)")
    a = ap.parse_args()
    with open(a.experiment) as f:
        e = json.load(f)
    n = write_inputs(e, a.dir, a.seed, a.level_start, a.release_at_rest, a.snapshot_every)
    print("wrote %s/in.pile and base.data (%d base spheres)" % (a.dir, n))


if __name__ == "__main__":
    main()
