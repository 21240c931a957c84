// Biased random walks on hand-made contact networks with known answers (SPEC section 5).
#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include "ensemble/reducers/drift.hpp"
#include "ensemble/reducers/random_walks.hpp"

using namespace forceline::ensemble::reducers;

namespace {

struct Builder {
  ContactNetwork n;
  int particle(double x, double z, double m = 1.0, bool frozen = false) {
    n.id.push_back(static_cast<std::int64_t>(n.x.size()) + 1);
    n.x.push_back(x);
    n.y.push_back(0);
    n.z.push_back(z);
    n.radius.push_back(0.5);
    n.mass.push_back(m);
    n.fz.push_back(0);
    n.frozen.push_back(frozen ? 1 : 0);
    return static_cast<int>(n.x.size()) - 1;
  }
  // a compressive contact of normal force magnitude f between a (above) and b (or a wall)
  void contact(int a, int b, double f, int wall = -1) {
    double nx = 0, nz = 1;
    if (b >= 0) {
      const double dx = n.x[a] - n.x[b], dz = n.z[a] - n.z[b], d = std::hypot(dx, dz);
      nx = dx / d;
      nz = dz / d;
    }
    n.a.push_back(a);
    n.b.push_back(b);
    n.wall.push_back(wall);
    n.nx.push_back(nx);
    n.ny.push_back(0);
    n.nz.push_back(nz);
    n.fnx.push_back(f * nx);
    n.fny.push_back(0);
    n.fnz.push_back(f * nz);
    n.ftx.push_back(0);
    n.fty.push_back(0);
    n.ftz.push_back(0);
  }
};

}  // namespace

TEST_CASE("a vertical column sends all its load straight down") {
  Builder b;
  const int base = b.particle(0, 0, 1, true);
  int below = base;
  for (int k = 1; k <= 10; ++k) {
    const int p = b.particle(0, k, 1.0 + 0.1 * k);
    b.contact(p, below, 5.0);
    below = p;
  }
  const auto g = build_walk_graph(b.n, {});
  const auto s = exact_sweep(b.n, g);
  CHECK(s.frozen_load == doctest::Approx(b.n.weight()).epsilon(1e-14));
  CHECK(s.stranded == 0);
  // the contact under particle k carries the weight of k and everything above it
  double above = 0;
  for (int k = 10; k >= 1; --k) {
    above += 1.0 + 0.1 * k;
    CHECK(s.carried[static_cast<std::size_t>(k - 1)] == doctest::Approx(above).epsilon(1e-14));
  }
}

TEST_CASE("a symmetric binary tree splits the load equally") {
  Builder b;
  // levels 0 (top, 1 node) .. 4 (16 frozen leaves); node j of level l at x = (j + 0.5) 2^(4-l)
  std::vector<std::vector<int>> level(5);
  for (int l = 0; l <= 4; ++l)
    for (int j = 0; j < (1 << l); ++j)
      level[static_cast<std::size_t>(l)].push_back(
          b.particle((j + 0.5) * (1 << (4 - l)), 4 - l, 1.0, l == 4));
  for (int l = 0; l < 4; ++l)
    for (int j = 0; j < (1 << l); ++j) {
      b.contact(level[static_cast<std::size_t>(l)][static_cast<std::size_t>(j)],
                level[static_cast<std::size_t>(l + 1)][static_cast<std::size_t>(2 * j)], 2.0);
      b.contact(level[static_cast<std::size_t>(l)][static_cast<std::size_t>(j)],
                level[static_cast<std::size_t>(l + 1)][static_cast<std::size_t>(2 * j + 1)], 2.0);
    }
  const auto s = exact_sweep(b.n, build_walk_graph(b.n, {}));
  // each leaf receives 1/16 of the top's weight + 1/8 of level 1 + 1/4 level 2 + 1/2 level 3
  const double leaf = 1.0 / 16 + 2.0 / 16 + 4.0 / 16 + 8.0 / 16;
  for (int leafj : level[4])
    CHECK(s.load[static_cast<std::size_t>(leafj)] == doctest::Approx(leaf).epsilon(1e-14));
  CHECK(s.conservation_error() == doctest::Approx(0.0).epsilon(1e-14));
}

namespace {

// A random layered network: 8 layers of 6 nodes, each mobile node resting on 1-3 random
// nodes of the layer below with random forces; a floor wall under the bottom layer, and a
// node with nothing below (stranded) in layer 3.
Builder random_network(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Builder b;
  std::vector<std::vector<int>> layer(8);
  for (int l = 0; l < 8; ++l)
    for (int j = 0; j < 6; ++j)
      layer[static_cast<std::size_t>(l)].push_back(
          b.particle(j + 0.3 * u(rng), l + 0.2 * u(rng), 0.5 + u(rng), false));
  for (int l = 1; l < 8; ++l)
    for (int j = 0; j < 6; ++j) {
      const int p = layer[static_cast<std::size_t>(l)][static_cast<std::size_t>(j)];
      if (l == 3 && j == 2) continue;  // stranded
      const int nb = 1 + static_cast<int>(u(rng) * 3);
      for (int q = 0; q < nb; ++q)
        b.contact(p, layer[static_cast<std::size_t>(l - 1)][static_cast<std::size_t>(u(rng) * 6)],
                  0.1 + u(rng));
    }
  for (int j = 0; j < 6; ++j) b.contact(layer[0][static_cast<std::size_t>(j)], -1, 1.0, 0);
  b.n.wall_names = {"floor"};
  return b;
}

}  // namespace

TEST_CASE("boundary loads plus stranded load equal the total weight to 1e-12") {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    Builder b = random_network(seed);
    const auto s = exact_sweep(b.n, build_walk_graph(b.n, {}));
    CHECK(s.stranded_particles >= 1);
    CHECK(s.stranded > 0);
    CHECK(std::fabs(s.conservation_error()) < 1e-12);
  }
}

TEST_CASE("the exact sweep and 1e5 Monte-Carlo walks agree within their statistical error") {
  Builder b = random_network(7);
  const auto g = build_walk_graph(b.n, {});
  const auto exact = exact_sweep(b.n, g);
  std::vector<std::int32_t> starts;
  for (std::size_t i = 0; i < b.n.particles(); ++i) starts.push_back(static_cast<std::int32_t>(i));
  const int per = 2100;  // 48 starts x 2100 = 1.0e5 walks
  const auto w = monte_carlo_walks(b.n, g, starts, per, 99);
  // estimate F per contact: each walk carries w_start / per along every contact it takes
  std::vector<double> F(b.n.contacts(), 0.0), F2(b.n.contacts(), 0.0);
  for (std::size_t k = 0; k < w.walks(); ++k) {
    const double share = g.weight[static_cast<std::size_t>(w.start[k])] / per;
    for (auto v = w.offsets[k] + 1; v < w.offsets[k + 1]; ++v) {
      F[static_cast<std::size_t>(w.contact[static_cast<std::size_t>(v)])] += share;
      F2[static_cast<std::size_t>(w.contact[static_cast<std::size_t>(v)])] += share * share * per;
    }
  }
  int checked = 0;
  double worst = 0;
  for (std::size_t c = 0; c < F.size(); ++c) {
    if (exact.carried[c] == 0) continue;
    // per-start indicator variance bounded by sum over starts of w^2/per: use 5 sigma of
    // the binomial error of the estimate
    const double sigma = std::sqrt(F2[c] / per) + 1e-12;
    worst = std::max(worst, std::fabs(F[c] - exact.carried[c]) / sigma);
    CHECK(std::fabs(F[c] - exact.carried[c]) < 5 * sigma);
    ++checked;
  }
  MESSAGE(checked << " contacts compared; worst deviation " << worst << " sigma");
  CHECK(checked > 60);
}

TEST_CASE("a lattice with a prescribed bias has the analytic drift and diffusivity") {
  // nodes (i, k) at x = i, z = -k; each rests on (i-1, k+1) with force 1-p and (i+1, k+1)
  // with force p: every step dz = 1, dx = +1 w.p. p, -1 otherwise, so
  // u = 2p - 1 and D = Var(dx) / 2 = 2 p (1 - p)
  const double p = 0.7;
  const int K = 60, W = 2 * K + 3;
  Builder b;
  std::vector<int> node(static_cast<std::size_t>(W * (K + 1)));
  for (int k = 0; k <= K; ++k)
    for (int i = 0; i < W; ++i)
      node[static_cast<std::size_t>(k * W + i)] = b.particle(i - K - 1, -k, 1.0, k == K);
  for (int k = 0; k < K; ++k)
    for (int i = 1; i + 1 < W; ++i) {
      const int a = node[static_cast<std::size_t>(k * W + i)];
      b.contact(a, node[static_cast<std::size_t>((k + 1) * W + i - 1)], 1 - p);
      b.contact(a, node[static_cast<std::size_t>((k + 1) * W + i + 1)], p);
    }
  const auto g = build_walk_graph(b.n, {});
  const std::vector<std::int32_t> starts = {
      node[static_cast<std::size_t>(K + 1)]};  // centre of the top row
  const int per = 20000;
  const auto w = monte_carlo_walks(b.n, g, starts, per, 5);
  BinGrid grid;
  grid.c0 = -K - 1.5;
  grid.dc = 2 * K + 3;
  grid.nc = 1;
  grid.z0 = -K - 1;
  grid.dz = K + 2;
  grid.nz = 1;
  DriftField drift(grid);
  drift.add(w);
  const double u = drift.u()[0];
  // 1.2e6 steps: the standard error of u is sqrt(4p(1-p)/1.2e6) = 8e-4
  CHECK(u == doctest::Approx(2 * p - 1).epsilon(0.01));
  const auto d = diffusivity(w, per, 1.0, 40, 5, 40);
  MESSAGE("u = " << u << " (exact " << 2 * p - 1 << "), D = " << d.D_x << " (exact "
                 << 2 * p * (1 - p) << ")");
  // the variance at depth 40 from 2e4 walks has a relative error sqrt(2/2e4) = 1%
  CHECK(d.D_x == doctest::Approx(2 * p * (1 - p)).epsilon(0.03));
  CHECK(d.D_y == 0.0);
}

#include "ensemble/reducers/drift_fits.hpp"

TEST_CASE("drift fits recover the paper's forms from exact profiles") {
  std::vector<double> x, lin, sh, pw, ex;
  for (int i = -9; i <= 9; ++i) {
    x.push_back(i + 0.5);
    lin.push_back(1.3e-3 * (i + 0.5));                  // eq. 2.8b
    sh.push_back(0.17 * std::sinh(0.135 * (i + 0.5)));  // eq. 2.8a
  }
  std::vector<double> r;
  for (int i = 0; i < 40; ++i) {
    r.push_back(1 + 2.2 * i);
    pw.push_back(0.28 * std::pow(r.back() / 90, 0.29));              // eq. 2.7a
    ex.push_back(-0.1 + 6.6e-4 * std::exp(0.148 * r.back() / 2.2));  // eq. 2.9 on 0..40
  }
  const auto fl = fit_drift("linear", x, lin);
  CHECK(fl.params[0] == doctest::Approx(1.3e-3).epsilon(1e-10));
  const auto fs = fit_drift("sinh", x, sh);
  // the golden-section search stops at 1e-10 relative in b: parameters to ~1e-6
  CHECK(fs.params[0] == doctest::Approx(0.17).epsilon(1e-5));
  CHECK(fs.params[1] == doctest::Approx(0.135).epsilon(1e-5));
  const auto fp = fit_drift("power", r, pw, 90);
  CHECK(fp.params[0] == doctest::Approx(0.28).epsilon(1e-5));
  CHECK(fp.params[1] == doctest::Approx(0.29).epsilon(1e-5));
  std::vector<double> rr;
  for (double v : r) rr.push_back(v / 2.2);
  const auto fe = fit_drift("exponential", rr, ex);
  CHECK(fe.params[0] == doctest::Approx(-0.1).epsilon(1e-4));
  CHECK(fe.params[1] == doctest::Approx(6.6e-4).epsilon(1e-4));
  CHECK(fe.params[2] == doctest::Approx(0.148).epsilon(1e-5));
  CHECK(fe.rms < 1e-8);
  // the peripheral form made to vanish on the axis, a r + B (exp(b r) - 1): the paper's
  // constant -0.1 traded for a linear term -0.1 / 20 that reaches it half way to the wall
  std::vector<double> ea;
  for (double v : rr) ea.push_back(-0.005 * v + 6.6e-4 * std::expm1(0.148 * v));
  const auto fa = fit_drift("exponential_axis", rr, ea);
  CHECK(fa.params[0] == doctest::Approx(-0.005).epsilon(1e-5));
  CHECK(fa.params[1] == doctest::Approx(6.6e-4).epsilon(1e-5));
  CHECK(fa.params[2] == doctest::Approx(0.148).epsilon(1e-5));
  CHECK(fa.rms < 1e-8);
  // the paper's own profile has u(0) = -0.1: the form that is 0 at r = 0 cannot match it
  CHECK(fit_drift("exponential_axis", rr, ex).rms > 1e-3);
  for (const auto* f : {&fs, &fp, &fe, &fa}) CHECK_FALSE(f->at_search_bound);
  // every form the list names is one fit_drift knows, and an unknown one is told the list
  for (const auto& form : drift_forms()) CHECK_NOTHROW(fit_drift(form, rr, ea, 40));
  CHECK_THROWS_WITH(fit_drift("janssen", rr, ea), doctest::Contains(drift_forms_text().c_str()));
  // a profile flat but for a jump at its last point wants an ever faster exponential: b
  // stops at the top of its range, and the fit says so
  std::vector<double> c5 = {1, 3, 5, 7, 9}, u5 = {-0.05, -0.05, -0.05, -0.05, -0.3};
  const auto step = fit_drift("exponential", c5, u5);
  CHECK(step.params[2] == doctest::Approx(1.0));
  CHECK(step.at_search_bound);
  CHECK(step.search_hi == 1.0);
}

namespace {
// Bins of a rained 2-D/3-D pile in r-z: a cone of radius R0 at the base and height H0, so
// R_z = R0 (1 - z / H0); every bin centre inside it carries a step count.
struct PileBins {
  DriftPoints pts;
  static double radius_at(double z) { return 30.0 * (1 - z / 12.0); }
  PileBins() {
    std::mt19937_64 rng(7);
    std::uniform_int_distribution<int> steps(20, 400);
    for (double z = 1; z < 12; z += 2)
      for (double r = 1; r < radius_at(z); r += 2) {
        pts.c.push_back(r);
        pts.z.push_back(z);
        pts.weight.push_back(steps(rng));
      }
  }
};
double eq_2_7b(double s) {
  return 0.32 * s + 0.3 * s * s - 0.44 * s * s * s;
}
}  // namespace

TEST_CASE("cubic drift fit (eq. 2.7b) recovers exact coefficients to round-off") {
  PileBins b;
  for (std::size_t q = 0; q < b.pts.c.size(); ++q)
    b.pts.u.push_back(eq_2_7b(b.pts.c[q] / PileBins::radius_at(b.pts.z[q])));
  const auto fit = fit_drift("cubic", b.pts, PileBins::radius_at);
  REQUIRE(fit.params.size() == 3);
  CHECK(fit.points == static_cast<int>(b.pts.c.size()));
  // a QR of a ~50 x 3 matrix with s in (0, 1): condition number ~1e2, so errors ~1e-14
  CHECK(std::fabs(fit.params[0] - 0.32) < 1e-12);
  CHECK(std::fabs(fit.params[1] - 0.30) < 1e-12);
  CHECK(std::fabs(fit.params[2] + 0.44) < 1e-12);
  CHECK(fit.rms < 1e-14);
  // R_z matters: the same data with a constant R (the base radius) do not fit the cubic
  const auto flat = fit_drift("cubic", b.pts, [](double) { return 30.0; });
  CHECK(flat.rms > 1e-3);
}

TEST_CASE("cubic drift fit with noise: coefficients within their standard errors") {
  // bin means of w steps carry noise sigma / sqrt(w): the step-weighted fit is the best
  // linear unbiased one, with covariance sigma^2 (G^T W G)^-1, computed here independently
  PileBins b;
  const double sigma = 0.2;  // per step
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, 1.0);
  double M[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}, wsum = 0;
  for (std::size_t q = 0; q < b.pts.c.size(); ++q) {
    const double s = b.pts.c[q] / PileBins::radius_at(b.pts.z[q]), w = b.pts.weight[q];
    b.pts.u.push_back(eq_2_7b(s) + sigma / std::sqrt(w) * noise(rng));
    const double g[3] = {s, s * s, s * s * s};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) M[i][j] += w * g[i] * g[j];
    wsum += w;
  }
  const double det = M[0][0] * (M[1][1] * M[2][2] - M[1][2] * M[2][1]) -
                     M[0][1] * (M[1][0] * M[2][2] - M[1][2] * M[2][0]) +
                     M[0][2] * (M[1][0] * M[2][1] - M[1][1] * M[2][0]);
  const double inv_diag[3] = {(M[1][1] * M[2][2] - M[1][2] * M[2][1]) / det,
                              (M[0][0] * M[2][2] - M[0][2] * M[2][0]) / det,
                              (M[0][0] * M[1][1] - M[0][1] * M[1][0]) / det};
  const auto fit = fit_drift("cubic", b.pts, PileBins::radius_at);
  const double exact[3] = {0.32, 0.30, -0.44};
  for (int k = 0; k < 3; ++k) {
    const double se = sigma * std::sqrt(inv_diag[k]);
    MESSAGE("coefficient " << k << ": " << fit.params[k] << " (exact " << exact[k] << ", s.e. "
                           << se << ")");
    // 4 standard errors: a fixed seed, and a false alarm at 6e-5 per coefficient otherwise
    CHECK(std::fabs(fit.params[k] - exact[k]) < 4 * se);
  }
  // weighted mean square residual: (n - 3) sigma^2 / sum w in expectation, relative spread
  // sqrt(2 / (n - 3)) ~ 0.2 with ~50 bins: within a factor 2
  const double expected = std::sqrt((fit.points - 3) * sigma * sigma / wsum);
  CHECK(fit.rms > expected / 2);
  CHECK(fit.rms < expected * 2);
}
