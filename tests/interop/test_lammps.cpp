// forceline against LAMMPS itself (issue 2): the same small runs in `lmp` (inputs written
// here, SPEC section 2 "Matching LAMMPS") and in core::Simulation, compared snapshot by
// snapshot in x, v, omega, f and torque, each relative to its largest |value| over the run.
#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "lammps_support.hpp"

using namespace forceline;
namespace lmp = forceline::test::lammps;

namespace {

core::SimulationConfig base_config(core::ContactLaw law, double gamma_t, double mu) {
  core::SimulationConfig c;
  c.contact.law = law;
  c.contact.kn = 2e5;
  c.contact.kt = 2.0 / 7.0 * 2e5;
  c.contact.gamma_n = 50;
  c.contact.gamma_t = gamma_t;
  c.contact.mu = mu;
  c.dt = 1e-4;
  c.skin = 0.1;
  c.gravity = {0, 0, 0};
  c.box.lo = {-10, -10, -10};
  c.box.hi = {10, 10, 10};
  return c;
}

const char* law_name(core::ContactLaw law) {
  return law == core::ContactLaw::hooke ? "hooke" : "hertz";
}

// Where the tangential force sits on the Coulomb cone, |F_t| = mu |F_n| (the clamp
// branch), and in how many snapshots there is a contact at all. The contact force on
// particle `a` is its force less gravity; its partner is particle `b` or, for b < 0, the
// plane z = 0.
struct ConeCount {
  int contact = 0, on_cone = 0;
};
ConeCount cone_count(const std::vector<lmp::Frame>& frames, std::size_t a, int b,
                     const core::Particles& p, double mu, double g) {
  ConeCount n;
  for (const auto& f : frames) {
    double d[3];
    double radsum = p.radius[a];
    for (int k = 0; k < 3; ++k) d[k] = b < 0 ? (k == 2 ? f.q[2][a] : 0.0) : f.q[k][a] - f.q[k][b];
    if (b >= 0) radsum += p.radius[static_cast<std::size_t>(b)];
    const double r = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (r >= radsum) continue;
    const double F[3] = {f.q[9][a], f.q[10][a], f.q[11][a] + p.mass[a] * g};
    const double fn = (F[0] * d[0] + F[1] * d[1] + F[2] * d[2]) / r;
    double ft2 = 0;
    for (int k = 0; k < 3; ++k) ft2 += std::pow(F[k] - fn * d[k] / r, 2);
    ++n.contact;
    // on the cone to round-off (the clamp makes |F_t| = mu |F_n| up to a few ulps)
    if (std::fabs(std::sqrt(ft2) - mu * std::fabs(fn)) <= 1e-9 * std::fabs(fn)) ++n.on_cone;
  }
  return n;
}

// Largest relative difference allowed where no chaos can amplify round-off: one pair or
// one wall contact, and the kernels follow LAMMPS' expressions operation by operation, so
// the codes differ only where an operand order differs (which sphere is i: the Hertz factor
// R_i R_j, the sum R_i w_i + R_j w_j), a few ulps per step growing at most linearly over a
// few hundred steps (~1e-13). 1e-10 is the bound of issue 2.
constexpr double kTwoBodyTolerance = 1e-10;

void check_two_body(const lmp::Difference& d, const std::string& name) {
  MESSAGE("LAMMPS " << name << ": max relative difference " << lmp::relative_summary(d));
  for (int q = 0; q < lmp::kQuantities; ++q) {
    INFO(name << " " << lmp::quantity_name(q) << " scale " << d.scale[q]);
    CHECK(d.scale[q] > 0);
    CHECK(d.max_relative(q) <= kTwoBodyTolerance);
  }
}

}  // namespace

TEST_CASE("LAMMPS: two-sphere oblique collisions with spin agree to 1e-10 of scale") {
  const std::string exe = lmp::lmp_or_skip();
  if (exe.empty()) return;
  struct Regime {
    const char* name;
    double mu;
    double w1[3], w2[3];
    bool slides;
  };
  // Sliding: small mu and fast spins, so the tangential force is clamped to the cone for
  // most of the contact. Sticking: large mu and slow spins, the cone is never reached while
  // the spheres press on each other.
  const Regime regimes[] = {{"slide", 0.1, {0, 0, 8}, {3, -2, 0}, true},
                            {"stick", 1.0, {0, 0, 0.5}, {0.2, 0, 0}, false}};
  for (auto law : {core::ContactLaw::hooke, core::ContactLaw::hertz})
    for (double gamma_t : {0.0, 25.0})
      for (const Regime& rg : regimes) {
        lmp::Run run;
        run.config = base_config(law, gamma_t, rg.mu);
        // two spheres of different radii and masses (m = d^3), impact parameter 0.36
        run.particles.add(1, 0.0, 0.0, 0.0, 0.45, 0.9 * 0.9 * 0.9);
        run.particles.add(2, 0.94, 0.35, 0.1, 0.55, 1.1 * 1.1 * 1.1);
        run.particles.vx = {0.6, -0.5};
        run.particles.vy = {0.05, -0.1};
        run.particles.vz = {0.0, 0.05};
        run.particles.wx = {rg.w1[0], rg.w2[0]};
        run.particles.wy = {rg.w1[1], rg.w2[1]};
        run.particles.wz = {rg.w1[2], rg.w2[2]};
        run.steps = 500;  // approach, the whole contact (Hertz: ~250 steps), separation
        run.every = 1;
        const std::string name = std::string("two spheres ") + law_name(law) +
                                 (gamma_t != 0 ? " gamma_t=25" : " gamma_t=0") + " " + rg.name;
        const auto ref = lmp::run_lammps(run, exe);
        const auto ours = lmp::run_forceline(run);
        const auto cone = cone_count(ref, 0, 1, run.particles, rg.mu, 0.0);
        MESSAGE(name << ": " << cone.contact << " snapshots in contact, " << cone.on_cone
                     << " on the Coulomb cone");
        CHECK(cone.contact > 30);
        if (rg.slides) {
          CHECK(cone.on_cone > cone.contact / 2);
        } else {
          // the cone may be reached only as the normal force vanishes at separation
          CHECK(cone.on_cone <= 2);
        }
        check_two_body(lmp::compare(ours, ref, run.config.box), name);
        if (law == core::ContactLaw::hooke && gamma_t == 0.0 && rg.slides) {
          // the comparison can fail: normal damping changed by 1 part in 1e7 must show
          lmp::Run off = run;
          off.config.contact.gamma_n *= 1 + 1e-7;
          const auto d = lmp::compare(lmp::run_forceline(off), ref, run.config.box);
          CHECK(d.max_relative(lmp::kVelocity) > kTwoBodyTolerance);
          CHECK(d.max_relative(lmp::kForce) > kTwoBodyTolerance);
        }
      }
}

TEST_CASE("LAMMPS: sphere landing spinning on a wall/gran plane agrees to 1e-10 of scale") {
  const std::string exe = lmp::lmp_or_skip();
  if (exe.empty()) return;
  for (auto law : {core::ContactLaw::hooke, core::ContactLaw::hertz})
    for (double gamma_t : {0.0, 25.0})
      for (bool resting : {false, true}) {
        lmp::Run run;
        run.config = base_config(law, gamma_t, 0.5);
        run.config.gravity = {0, 0, -1};
        core::Wall floor;
        floor.name = "floor";
        floor.axis = 2;
        floor.position = 0.0;
        floor.mu = 0.5;
        run.config.walls = {floor};
        const double R = 0.55;
        if (!resting) {
          // lands obliquely, spinning, and bounces off (Hertz contact ~400 steps)
          run.particles.add(1, 0.1, -0.2, R + 0.005, R, 8 * R * R * R);
          run.particles.vx = {0.4};
          run.particles.vy = {0.1};
          run.particles.vz = {-0.5};
          run.particles.wx = {2.0};
          run.particles.wy = {-6.0};
          run.particles.wz = {1.0};
          run.steps = 600;
          run.every = 1;
        } else {
          // starts pressed on the floor, sliding with spin, and goes over to rolling
          // (at t = 2 v0 / (7 mu g) ~ 0.17 for the slip speed here)
          run.particles.add(1, 0.1, -0.2, R - 1e-5, R, 8 * R * R * R);
          run.particles.vx = {0.3};
          run.particles.vy = {-0.05};
          run.particles.vz = {0.0};
          run.particles.wx = {0.5};
          run.particles.wy = {0.2};
          run.particles.wz = {3.0};
          run.steps = 3000;
          run.every = 10;
        }
        const std::string name = std::string("wall ") + law_name(law) +
                                 (gamma_t != 0 ? " gamma_t=25" : " gamma_t=0") +
                                 (resting ? " slide-to-roll" : " landing");
        const auto ref = lmp::run_lammps(run, exe);
        const auto ours = lmp::run_forceline(run);
        const auto cone = cone_count(ref, 0, -1, run.particles, floor.mu, 1.0);
        MESSAGE(name << ": " << cone.contact << " snapshots in contact, " << cone.on_cone
                     << " on the Coulomb cone");
        CHECK(cone.contact > 30);
        CHECK(cone.on_cone > 0);  // the slip phase exercises the Coulomb clamp
        check_two_body(lmp::compare(ours, ref, run.config.box), name);
      }
}

TEST_CASE("LAMMPS: two spheres colliding across a periodic boundary, newton off and on") {
  const std::string exe = lmp::lmp_or_skip();
  if (exe.empty()) return;
  for (bool newton : {false, true}) {
    lmp::Run run;
    run.config = base_config(core::ContactLaw::hooke, 25.0, 0.3);
    run.config.box.lo = {-3, -10, -10};
    run.config.box.hi = {3, 10, 10};
    run.config.box.periodic = {true, false, false};
    run.newton = newton;
    // 1 sits near x = 3, 2 near x = -3: they meet through the boundary while drifting
    // along +x fast enough (0.05 per 40 steps) that both are wrapped, one during the contact
    run.particles.add(1, 2.97, 0.0, 0.0, 0.45, 0.9 * 0.9 * 0.9);
    run.particles.add(2, -2.04, 0.2, -0.1, 0.55, 1.1 * 1.1 * 1.1);
    run.particles.vx = {12.5, 11.5};
    run.particles.vy = {0.0, 0.1};
    run.particles.vz = {0.05, 0.0};
    run.particles.wx = {1.0, 0.0};
    run.particles.wy = {0.0, -4.0};
    run.particles.wz = {5.0, 2.0};
    run.steps = 600;
    run.every = 1;
    const std::string name =
        std::string("periodic two spheres hooke gamma_t=25 newton ") + (newton ? "on" : "off");
    const auto ref = lmp::run_lammps(run, exe);
    const auto ours = lmp::run_forceline(run);
    // the contact happened, across the boundary, and the spheres were wrapped
    int contacts = 0;
    bool wrapped = false;
    for (const auto& f : ref) {
      double dx = f.q[0][0] - f.q[0][1];
      wrapped = wrapped || f.q[0][0] < 0 || f.q[0][1] > 0;
      dx -= 6 * std::round(dx / 6);
      const double dy = f.q[1][0] - f.q[1][1], dz = f.q[2][0] - f.q[2][1];
      contacts += std::sqrt(dx * dx + dy * dy + dz * dz) < 1.0;
    }
    MESSAGE(name << ": " << contacts << " snapshots in contact");
    CHECK(contacts > 30);
    CHECK(wrapped);
    check_two_body(lmp::compare(ours, ref, run.config.box), name);
  }
}

namespace {

// 32 polydisperse grains (d uniform in [0.8, 1.2], m = d^3) in two loose 4 x 4 layers:
// within a layer each grain is placed greedily a gap of 0.01 clear of its neighbours in
// the row and the row before (plus a random extra up to 0.02); the lower layer rests on the
// floor (overlap 1e-5, so its grains are in contact from step 0), the upper one is offset
// by half a grain into the hollows and starts 0.01 clear of everything below it. Small
// random velocities (|v_a| < 0.05) and spins (|w_a| < 0.5).
core::Particles landing_cluster(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> diam(0.8, 1.2), extra(0.0, 0.02), vel(-0.05, 0.05),
      spin(-0.5, 0.5);
  const double gap = 0.01, drop = 0.002;
  core::Particles p;
  std::int64_t id = 1;
  for (int layer = 0; layer < 2; ++layer) {
    const std::size_t first = p.size();
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 4; ++i) {
        const double r = 0.5 * diam(rng);
        const std::size_t self = p.size();
        double x = layer ? 0.5 : 0.0, y = layer ? 0.5 : 0.0;
        if (i > 0) x = p.x[self - 1] + p.radius[self - 1] + r + gap + extra(rng);
        // clear of the previous row of this layer
        if (j > 0)
          for (std::size_t k = first + 4 * (j - 1); k < first + 4 * j; ++k) {
            const double reach = r + p.radius[k] + gap, dx = x - p.x[k];
            if (std::fabs(dx) < reach) y = std::max(y, p.y[k] + std::sqrt(reach * reach - dx * dx));
          }
        if (j > 0) y += extra(rng);
        const double m = 8 * r * r * r;
        double z = r - m / 2e5;  // Hooke's static overlap m g / k_n
        if (layer) {
          z = r + drop;
          for (std::size_t k = 0; k < 16; ++k) {
            const double h2 = (x - p.x[k]) * (x - p.x[k]) + (y - p.y[k]) * (y - p.y[k]);
            const double reach = r + p.radius[k] + drop;
            if (h2 < reach * reach) z = std::max(z, p.z[k] + std::sqrt(reach * reach - h2));
          }
        }
        const std::size_t q = p.add(id++, x, y, z, r, m);
        p.vx[q] = 0.2 * vel(rng);
        p.vy[q] = 0.2 * vel(rng);
        p.vz[q] = layer ? 0.2 * vel(rng) : 0.0;  // the lower layer starts resting
        p.wx[q] = spin(rng);
        p.wy[q] = spin(rng);
        p.wz[q] = spin(rng);
      }
  }
  return p;
}

// Grains touching another grain or the floor z = 0 in a snapshot.
int grains_in_contact(const lmp::Frame& f, const core::Particles& p) {
  int n = 0;
  for (std::size_t a = 0; a < f.id.size(); ++a) {
    bool touch = f.q[2][a] < p.radius[a];
    for (std::size_t b = 0; b < f.id.size() && !touch; ++b) {
      if (b == a) continue;
      const double dx = f.q[0][a] - f.q[0][b], dy = f.q[1][a] - f.q[1][b],
                   dz = f.q[2][a] - f.q[2][b];
      const double rs = p.radius[a] + p.radius[b];
      touch = dx * dx + dy * dy + dz * dz < rs * rs;
    }
    n += touch;
  }
  return n;
}

}  // namespace

TEST_CASE("LAMMPS: 32-grain cluster landing on a floor stays within the chaos floor") {
  const std::string exe = lmp::lmp_or_skip();
  if (exe.empty()) return;
  for (auto law : {core::ContactLaw::hooke, core::ContactLaw::hertz}) {
    lmp::Run run;
    run.config = base_config(law, 0.0, 0.5);  // Silbert 2001: gamma_t = 0, mu = 0.5
    run.config.gravity = {0, 0, -1};
    run.config.box.lo = {-5, -5, -1};
    run.config.box.hi = {10, 10, 10};
    core::Wall floor;
    floor.axis = 2;
    floor.position = 0.0;
    floor.mu = 0.5;
    run.config.walls = {floor};
    run.particles = landing_cluster(2024);
    run.steps = 5000;
    run.every = 200;
    const std::string name = std::string("cluster ") + law_name(law);

    // The chaos floor: LAMMPS against itself with one coordinate of a grain in contact at
    // step 0 (the height of lower-layer grain 6, pressed on the floor) moved by one ulp.
    lmp::Run nudged = run;
    const std::size_t g = 5;
    REQUIRE(nudged.particles.id[g] == 6);
    REQUIRE(nudged.particles.z[g] < nudged.particles.radius[g]);
    nudged.particles.z[g] = std::nextafter(nudged.particles.z[g], INFINITY);
    const auto ref = lmp::run_lammps(run, exe);
    const auto floor_diff = lmp::compare(lmp::run_lammps(nudged, exe), ref, run.config.box);
    const auto ours = lmp::compare(lmp::run_forceline(run), ref, run.config.box);

    // most grains are in contact once landed: the mean over the second half of the run
    // (a few rattlers keep hopping, so one snapshot says little)
    double touching = 0;
    int counted = 0;
    for (const auto& f : ref)
      if (2 * f.step >= run.steps) {
        touching += grains_in_contact(f, run.particles);
        ++counted;
      }
    touching /= counted;
    MESSAGE(name << ": on average " << touching << " of 32 grains in contact over the second half");
    CHECK(touching > 16);
    // The floor reached by each snapshot: the running maximum of the LAMMPS-LAMMPS
    // difference. A snapshot where every grain the nudge has reached is in free flight shows
    // zero force difference though the velocities differ; that is no smaller floor.
    std::array<double, lmp::kQuantities> envelope{};
    for (std::size_t f = 0; f < ref.size(); ++f) {
      std::string line;
      char buf[96];
      for (int q = 0; q < lmp::kQuantities; ++q) {
        const double scale = ours.scale[q];
        envelope[q] = std::max(envelope[q], floor_diff.diff[f][q]);
        const double d = ours.diff[f][q], fl = envelope[q];
        std::snprintf(buf, sizeof buf, "  %s %.1e/%.1e", lmp::quantity_name(q), d / scale,
                      fl / scale);
        line += buf;
        INFO(name << " step " << ref[f].step << " " << lmp::quantity_name(q) << ": forceline " << d
                  << ", chaos floor " << fl << ", scale " << scale);
        // Within ten times what one ulp of input does to LAMMPS itself (the two codes sum
        // the contact forces of a grain in different orders, a perturbation of the same
        // size injected at every step), or 1e-12 of scale where the floor is still zero.
        CHECK(d <= std::max(10 * fl, 1e-12 * scale));
        // and in absolute terms still far below anything physical
        CHECK(d < 1e-8 * scale);
      }
      MESSAGE(name << " step " << ref[f].step << " (" << grains_in_contact(ref[f], run.particles)
                   << " grains in contact) relative diff forceline/floor:" << line);
    }
  }
}
