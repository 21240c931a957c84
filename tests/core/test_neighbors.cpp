// Oracle: the cell grid and Verlet list against an N^2 brute force (STYLE: Cabana, mesa_pd).
#include <doctest/doctest.h>

#include <algorithm>
#include <random>
#include <set>
#include <utility>

#include "core_support.hpp"

using namespace forceline;

namespace {

using PairSet = std::set<std::pair<std::int64_t, std::int64_t>>;

PairSet brute_force(const core::Particles& p, const core::Box& box, double skin) {
  PairSet s;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      if (p.frozen(i) && p.frozen(j)) continue;
      const double dx = core::separation(p.x[i], p.x[j], box.length(0), box.periodic[0]);
      const double dy = core::separation(p.y[i], p.y[j], box.length(1), box.periodic[1]);
      const double dz = core::separation(p.z[i], p.z[j], box.length(2), box.periodic[2]);
      const double cut = p.radius[i] + p.radius[j] + skin;
      if (dx * dx + dy * dy + dz * dz < cut * cut)
        s.insert({std::min(p.id[i], p.id[j]), std::max(p.id[i], p.id[j])});
    }
  return s;
}

PairSet listed(const core::Simulation& sim) {
  PairSet s;
  const auto& nb = sim.neighbors();
  const auto& p = sim.particles();
  for (std::size_t i = 0; i < nb.rows(); ++i)
    for (auto k = nb.offsets[i]; k < nb.offsets[i + 1]; ++k) {
      const auto j = static_cast<std::size_t>(nb.j[static_cast<std::size_t>(k)]);
      const auto key = std::make_pair(std::min(p.id[i], p.id[j]), std::max(p.id[i], p.id[j]));
      CHECK_MESSAGE(s.insert(key).second, "pair listed twice");
    }
  return s;
}

void check_config(std::array<bool, 3> periodic, std::array<double, 3> L, int n, bool touch_bounds,
                  std::uint64_t seed, int threads) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1), d(0.8, 1.2);
  core::SimulationConfig cfg = test::silbert_config();
  cfg.box.lo = {-L[0] / 2, -L[1] / 2, 0};
  cfg.box.hi = {L[0] / 2, L[1] / 2, L[2]};
  cfg.box.periodic = periodic;
  cfg.threads = threads;
  cfg.max_overlap = 1e9;  // random placement overlaps freely; only the lists matter here
  core::Particles p;
  for (int i = 0; i < n; ++i) {
    double pos[3];
    for (int a = 0; a < 3; ++a) {
      pos[a] = cfg.box.lo[static_cast<std::size_t>(a)] + u(rng) * L[static_cast<std::size_t>(a)];
      if (touch_bounds && i % 7 == 0)
        pos[a] = cfg.box.lo[static_cast<std::size_t>(a)];  // exactly on lo
      if (touch_bounds && i % 11 == 0)
        pos[a] = std::nextafter(cfg.box.hi[static_cast<std::size_t>(a)], 0.0);
    }
    const double r = 0.5 * d(rng);
    p.add(i + 1, pos[0], pos[1], pos[2], r, test::sphere_mass(r), 1,
          i % 5 == 0 ? core::kFrozen : 0u);
  }
  core::Simulation sim(cfg, p);
  sim.setup();
  const PairSet expected = brute_force(sim.particles(), cfg.box, cfg.skin);
  const PairSet got = listed(sim);
  CHECK(got.size() == expected.size());
  CHECK(got == expected);
}

}  // namespace

TEST_CASE("neighbour list equals N^2 brute force: open box, polydisperse, with frozen") {
  check_config({false, false, false}, {9, 8, 7}, 300, false, 1, 1);
}
TEST_CASE("neighbour list equals N^2 brute force: periodic x and y") {
  check_config({true, true, false}, {8, 9, 6}, 300, false, 2, 1);
}
TEST_CASE("neighbour list equals N^2 brute force: particles on the box bounds") {
  check_config({true, false, false}, {7, 7, 7}, 250, true, 3, 1);
  check_config({false, true, true}, {7, 7, 7}, 250, true, 4, 1);
}
TEST_CASE("neighbour list equals N^2 brute force: small periodic boxes (2 and 3 cells)") {
  check_config({true, true, true}, {5.5, 3.5, 6.5}, 100, true, 5, 1);
}
TEST_CASE("neighbour list equals N^2 brute force at 2 threads") {
  check_config({true, true, false}, {10, 10, 8}, 500, true, 6, 2);
}

TEST_CASE("neighbour list stays complete as particles move (rebuild at half the skin)") {
  // after every step, every touching pair must be in the list (else a contact is missed)
  core::SimulationConfig cfg = test::silbert_config();
  cfg.box.lo = {0, 0, 0};
  cfg.box.hi = {6, 6, 6};
  cfg.box.periodic = {true, true, true};
  cfg.contact.mu = 0;
  core::Simulation sim(cfg, test::lattice_cluster(5, 5, 5, 1.2, 3.0, 11));
  sim.setup();
  for (int s = 0; s < 400; ++s) {
    sim.step();
    if (s % 20 != 0) continue;
    const auto& p = sim.particles();
    const PairSet touching = [&] {
      PairSet t;
      for (const auto& e : brute_force(p, cfg.box, 0.0)) t.insert(e);
      return t;
    }();
    const PairSet got = listed(sim);
    for (const auto& e : touching) CHECK(got.count(e) == 1);
  }
  CHECK(sim.rebuild_count() > 1);
}
