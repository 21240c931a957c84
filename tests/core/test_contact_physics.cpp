// Physics of the contact law against analytic results (SPEC section 2).
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "core_support.hpp"

using namespace forceline;

namespace {

// Head-on collision of two equal unit spheres (m_eff = 1/2) starting exactly at touch, so
// the contact begins on a step boundary; returns the coefficient of restitution.
double restitution(double dt, double gamma_n) {
  core::SimulationConfig cfg = test::silbert_config();
  cfg.dt = dt;
  cfg.contact.gamma_n = gamma_n;
  core::Particles p;
  p.add(1, -0.5, 0, 0, 0.5, 1.0);
  p.add(2, 0.5, 0, 0, 0.5, 1.0);
  p.vx = {0.5, -0.5};
  core::Simulation sim(cfg, p);
  sim.setup();
  const double v0 = 1.0;
  for (int s = 0; s < 10'000'000; ++s) {
    sim.step();
    const auto& q = sim.particles();
    const std::size_t a = test::index_of(q, 1), b = test::index_of(q, 2);
    const double gap = (q.x[b] - q.x[a]) - (q.radius[a] + q.radius[b]);
    if (gap > 0 && q.vx[b] > q.vx[a]) return (q.vx[b] - q.vx[a]) / v0;
  }
  return NAN;
}

// Analytic damped oscillator m_eff x'' + m_eff gamma_n x' + k_n x = 0: the contact lasts
// pi / omega with omega^2 = k_n/m_eff - gamma_n^2/4, and e = exp(-gamma_n/2 * pi/omega).
double restitution_exact(double kn, double meff, double gamma_n) {
  const double omega = std::sqrt(kn / meff - 0.25 * gamma_n * gamma_n);
  return std::exp(-0.5 * gamma_n * M_PI / omega);
}

}  // namespace

TEST_CASE("normal restitution converges at first order to the damped oscillator (Hooke)") {
  const double exact = restitution_exact(2e5, 0.5, 50.0);
  // dt = t_c / N puts the end of the contact at the same phase of a step for every dt, so
  // the error is the clean first-order term (switch-on of damping inside a step), not a
  // phase-dependent scatter
  const double omega = std::sqrt(2e5 / 0.5 - 0.25 * 50.0 * 50.0);
  const double t_c = M_PI / omega;
  const double dts[3] = {t_c / 50, t_c / 100, t_c / 200};
  double err[3];
  for (int k = 0; k < 3; ++k) {
    err[k] = std::fabs(restitution(dts[k], 50.0) - exact) / exact;
    MESSAGE("dt = " << dts[k] << ": e = " << exact * (1 + err[k]) << ", relative error " << err[k]);
  }
  const double order1 = std::log2(err[0] / err[1]);
  const double order2 = std::log2(err[1] / err[2]);
  MESSAGE("observed orders " << order1 << ", " << order2 << " (exact e = " << exact << ")");
  // first order expected; +-0.15 allows the second-order share at these dt
  CHECK(order1 == doctest::Approx(1.0).epsilon(0.15));
  CHECK(order2 == doctest::Approx(1.0).epsilon(0.15));
  // the requirement: 1e-3 at dt <= 1e-5
  const double e5 = std::fabs(restitution(1e-5, 50.0) - exact) / exact;
  MESSAGE("dt = 1e-5: relative error " << e5);
  CHECK(e5 < 1e-3);
  // elastic limit: no damping gives e = 1 up to the same first-order switch error
  CHECK(restitution(1e-5, 0.0) == doctest::Approx(1.0).epsilon(1e-3));
}

namespace {

struct RollResult {
  double t_stick = -1;             // first time |F_t| < mu |F_n| after sliding
  double max_cone_deviation = 0;   // max | |F_t| / (mu |F_n|) - 1 | while sliding
  double ratio_after = 0;          // max |F_t| / (mu |F_n|) in [t* + 0.3, end]
  double v_mean = 0, rw_mean = 0;  // time averages over the last 0.5 time units
};

// A unit-diameter sphere on a frictional floor, launched sliding without spin at v0.
RollResult roll(double gamma_t, double v0, double t_end) {
  core::SimulationConfig cfg = test::silbert_config();
  cfg.gravity = {0, 0, -1};
  cfg.contact.gamma_t = gamma_t;
  core::Wall floor;
  floor.axis = 2;
  floor.position = 0;
  floor.mu = 0.5;
  cfg.walls = {floor};
  const double R = 0.5, m = 1.0;
  core::Particles p;
  p.add(1, 0, 0, R - m / cfg.contact.kn, R, m);  // at the static overlap m g / k_n
  p.vx[0] = v0;
  core::Simulation sim(cfg, p);
  sim.setup();
  RollResult out;
  const double t_star = 2 * v0 / (7 * 0.5);
  const auto steps = static_cast<std::int64_t>(t_end / cfg.dt);
  double sv = 0, sw = 0;
  std::int64_t navg = 0;
  for (std::int64_t s = 0; s < steps; ++s) {
    sim.step();
    const auto& q = sim.particles();
    // the floor is the only contact: its force is the particle's force minus gravity
    const double fn = q.fz[0] + m;
    const double ft = std::hypot(q.fx[0], q.fy[0]);
    const double ratio = ft / (0.5 * std::fabs(fn));
    const double t = sim.time();
    if (out.t_stick < 0 && t > 0.01 && ratio < 1 - 1e-9) out.t_stick = t;
    if (out.t_stick < 0 && t > 0.01)
      out.max_cone_deviation = std::max(out.max_cone_deviation, std::fabs(ratio - 1));
    if (t > t_star + 0.3) out.ratio_after = std::max(out.ratio_after, ratio);
    if (t > t_end - 0.5) {
      sv += q.vx[0];
      sw += R * q.wy[0];
      ++navg;
    }
  }
  out.v_mean = sv / navg;
  out.rw_mean = sw / navg;
  return out;
}

}  // namespace

TEST_CASE("sliding sphere on a frictional wall reaches rolling at 5/7 v0 at t = 2 v0 / (7 mu g)") {
  const double v0 = 1.0;
  const RollResult r = roll(0.0, v0, 1.6);
  const double t_star = 2 * v0 / (7 * 0.5);
  MESSAGE("t_stick = " << r.t_stick << " (analytic " << t_star << "), <v> = " << r.v_mean
                       << " (5/7 v0 = " << 5.0 / 7 * v0 << "), <R w_y> = " << r.rw_mean);
  // the spring must unload from mu F_n / k_t ~ 1e-5 d_p as slip stops: a few steps
  CHECK(r.t_stick == doctest::Approx(t_star).epsilon(2e-3));
  // undamped tangential spring rings after sticking (amplitude ~4e-3 of v0, period 0.014);
  // averaged over 35 periods the residue is < 1e-4, so 1e-3 is a real check of 5/7
  CHECK(r.v_mean == doctest::Approx(5.0 / 7 * v0).epsilon(1e-3));
  CHECK(r.rw_mean == doctest::Approx(r.v_mean).epsilon(1e-3));  // rolling without slipping
}

TEST_CASE("tangential force sits on the Coulomb cone while sliding and leaves it on sticking") {
  const double v0 = 1.0;
  const RollResult r = roll(25.0, v0, 1.6);  // gamma_t = gamma_n / 2 damps the ringing
  const double t_star = 2 * v0 / (7 * 0.5);
  MESSAGE("max deviation from the cone while sliding " << r.max_cone_deviation << ", t_stick "
                                                       << r.t_stick << ", max ratio after "
                                                       << r.ratio_after);
  // on the cone F_t is rescaled to mu|F_n| exactly: deviation is round-off only
  CHECK(r.max_cone_deviation < 1e-12);
  // it leaves the cone within 1% of the analytic time, not before and not never
  CHECK(r.t_stick == doctest::Approx(t_star).epsilon(1e-2));
  // and stays well inside it once rolling (the damped spring relaxes)
  CHECK(r.ratio_after < 0.2);
  CHECK(r.v_mean == doctest::Approx(5.0 / 7 * v0).epsilon(1e-3));
}

TEST_CASE("frictionless wall: a sphere sliding keeps its tangential velocity and spin") {
  core::SimulationConfig cfg = test::silbert_config();
  cfg.gravity = {0, 0, -1};
  core::Wall floor;
  floor.mu = 0.0;
  cfg.walls = {floor};
  core::Particles p;
  p.add(1, 0, 0, 0.5 - 1.0 / cfg.contact.kn, 0.5, 1.0);
  p.vx[0] = 0.7;
  p.vy[0] = -0.2;
  p.wz[0] = 3.0;
  p.wx[0] = 1.0;
  core::Simulation sim(cfg, p);
  sim.run(5000);
  const auto& q = sim.particles();
  // no tangential force at all: exact, not approximate
  CHECK(q.vx[0] == 0.7);
  CHECK(q.vy[0] == -0.2);
  CHECK(q.wz[0] == 3.0);
  CHECK(q.wx[0] == 1.0);
}

TEST_CASE("kernel normal force is minus the derivative of the elastic energy") {
  // Hooke U = k_n delta^2 / 2; Hertz U = (2/5) k_n sqrt(R_eff) delta^(5/2). Central
  // differences with h = 1e-7 have truncation ~h^2 U''' and round-off ~eps U / h: 1e-6.
  for (auto law : {core::ContactLaw::hooke, core::ContactLaw::hertz}) {
    core::ContactParams cp;
    cp.law = law;
    cp.gamma_n = 0;
    const double ri = 0.45, rj = 0.55, reff = ri * rj / (ri + rj);
    auto energy = [&](double r) {
      const double d = ri + rj - r;
      return law == core::ContactLaw::hooke ? 0.5 * cp.kn * d * d
                                            : 0.4 * cp.kn * std::sqrt(reff) * std::pow(d, 2.5);
    };
    for (double r : {0.999, 0.99, 0.97}) {
      core::ContactInput c{};
      c.delx = r;
      c.rsq = r * r;
      c.radsum = ri + rj;
      c.hertz_a = ri;
      c.hertz_b = rj;
      c.hertz_den = ri + rj;
      c.meff = 0.3;
      c.mu = 0.5;
      double sh[3] = {0, 0, 0};
      const auto o = law == core::ContactLaw::hooke
                         ? core::contact_force<core::ContactLaw::hooke>(cp, c, sh, true, 1e-4)
                         : core::contact_force<core::ContactLaw::hertz>(cp, c, sh, true, 1e-4);
      const double h = 1e-7;
      const double fd = -(energy(r + h) - energy(r - h)) / (2 * h);
      CHECK(o.fx == doctest::Approx(fd).epsilon(1e-6));
    }
  }
}

TEST_CASE(
    "history projection: plain (gran/*/history) shrinks it, rescaled (pair granular) keeps |s|") {
  // a contact whose normal has turned by 30 degrees since the history was stored along x
  core::ContactParams cp;
  cp.mu = 1e9;  // never slides: only the projection acts
  const double th = M_PI / 6;
  core::ContactInput c{};
  c.delx = -std::sin(th) * 0.99;
  c.delz = std::cos(th) * 0.99;
  c.rsq = 0.99 * 0.99;
  c.radsum = 1.0;
  c.meff = 0.5;
  c.mu = cp.mu;
  for (bool rescale : {false, true}) {
    cp.rescale_history = rescale;
    double s[3] = {1e-3, 0, 0};
    core::contact_force<core::ContactLaw::hooke>(cp, c, s, true, 0.0);  // dt = 0: no growth
    const double mag = std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    const double along_n = (s[0] * c.delx + s[2] * c.delz) / 0.99;
    CHECK(std::fabs(along_n) < 1e-18);  // tangent to the contact plane in both cases
    // plain projection keeps the tangential part |s| cos(30 deg); rescaling restores |s|
    CHECK(mag == doctest::Approx(rescale ? 1e-3 : 1e-3 * std::cos(th)).epsilon(1e-12));
  }
}

// The mode that kept the quick 3-D funnel pile from its static state (docs/DEPOSITION.md): a
// grain held between two contacts on one line, spinning about that line, has no relative
// tangential velocity at either contact ((w x n) = 0), so the law (no twisting or rolling
// resistance, SPEC section 2) never acts on its spin. Exact: the spin stays bitwise.
TEST_CASE("a grain spinning about the line of two opposite contacts keeps its spin") {
  core::SimulationConfig cfg = test::silbert_config();
  cfg.gravity = {0, 0, -1};
  core::Particles p;
  p.add(1, 0, 0, 0, 0.5, 1.0, 2, core::kFrozen);         // below
  p.add(2, 0, 0, 2 - 2e-5, 0.5, 1.0, 2, core::kFrozen);  // above, pressing slightly
  p.add(3, 0, 0, 1 - 1e-5, 0.5, 1.0);
  p.wz[2] = 0.1;
  core::Simulation sim(cfg, p);
  sim.run(100000);  // 10 time units
  const auto& q = sim.particles();
  const std::size_t g = test::index_of(q, 3);
  CHECK(q.wz[g] == 0.1);
  CHECK(q.wx[g] == 0.0);
  CHECK(q.wy[g] == 0.0);
  CHECK(q.x[g] == 0.0);
  CHECK(q.y[g] == 0.0);
}
