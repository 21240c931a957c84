// Oracle: the cell grid and Verlet list against an N^2 brute force (STYLE: Cabana, mesa_pd).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <utility>

#include "core/cell_grid.hpp"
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
TEST_CASE(
    "neighbour list equals N^2 brute force on a wide low box cut across y at 2 and 3 threads") {
  check_config({true, true, false}, {16, 16, 3}, 500, true, 7, 2);
  check_config({true, true, false}, {16, 16, 3}, 500, true, 8, 3);
  check_config({false, false, false}, {16, 16, 3}, 500, true, 9, 2);
}

TEST_CASE("the cell order runs slowest along the axis whose thread cuts cross the fewest cells") {
  const auto slowest = [](std::array<double, 3> L, std::array<bool, 3> periodic, int threads) {
    core::Box box;
    box.lo = {0, 0, 0};
    box.hi = L;
    box.periodic = periodic;
    const std::vector<double> none;
    core::CellGrid g;
    g.build(box, 1.0, none, none, none, threads);
    // the numbering is a bijection whatever the order: flat and coordinate invert each other
    const auto& n = g.dims();
    for (int iz = 0; iz < n[2]; ++iz)
      for (int iy = 0; iy < n[1]; ++iy)
        for (int ix = 0; ix < n[0]; ++ix) {
          const std::int32_t c = g.flat(ix, iy, iz);
          REQUIRE(g.coordinate(c, 0) == ix);
          REQUIRE(g.coordinate(c, 1) == iy);
          REQUIRE(g.coordinate(c, 2) == iz);
        }
    return g.slowest_axis();
  };
  // 1 thread: z slowest, as always
  CHECK(slowest({20, 20, 4}, {true, true, false}, 1) == 2);
  // a wide low periodic bed: cutting z crosses 20 x 20 cells, y twice (there and at the
  // wrap) 20 x 4 each: y
  CHECK(slowest({20, 20, 4}, {true, true, false}, 2) == 1);
  // a tall silo: z, the smallest cross-section
  CHECK(slowest({4, 4, 40}, {false, false, false}, 2) == 2);
  // x long, not periodic: one cut across 3 x 3 cells
  CHECK(slowest({40, 3, 3}, {false, false, false}, 2) == 0);
  // an axis with fewer than two cells per thread is not cut
  CHECK(slowest({3, 3, 20}, {false, false, false}, 2) == 2);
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

namespace {
struct WallRun {
  core::Particles particles;
  std::vector<std::vector<double>> wall_shear;
  std::vector<std::array<double, 3>> forces;  // every wall's force at the end of each phase
  std::vector<std::size_t> visits;            // every wall's visits at the end of each phase
  std::array<bool, 3> touched{};              // the wall pushed on a grain at some step
};

// Grains dropped into a finite tube standing on a floor, under a lid that first comes down,
// then stops, then the tube is lifted (grains pass under its rim) and stops: every kind of
// wall, moving and at rest, with friction (shear history set and cleared).
WallRun tube_run(bool candidates, int threads) {
  core::SimulationConfig cfg = test::silbert_config();
  cfg.gravity = {0, 0, -5};
  cfg.contact.gamma_n = 500;
  cfg.threads = threads;
  cfg.wall_candidates = candidates;
  cfg.box.lo = {-8, -8, -2};
  cfg.box.hi = {8, 8, 30};
  core::Wall floor;  // z = 0
  core::Wall tube;
  tube.kind = core::WallKind::cylinder;
  tube.radius = 4.2;
  tube.zlo = 0.3;
  tube.zhi = 12;
  core::Wall lid;
  lid.position = 10.6;
  cfg.walls = {floor, tube, lid};
  core::Simulation sim(cfg, test::lattice_cluster(5, 5, 8, 1.2, 1.0, 5, {-3, -3, 1}));
  WallRun r;
  const auto phase = [&](int steps) {
    for (int s = 0; s < steps; ++s) {
      sim.step();
      for (std::size_t w = 0; w < 3; ++w)
        r.touched[w] = r.touched[w] || sim.wall_force(w) != std::array<double, 3>{0, 0, 0};
    }
    for (std::size_t w = 0; w < 3; ++w) {
      r.forces.push_back(sim.wall_force(w));
      r.visits.push_back(sim.wall_visits(w));
    }
  };
  sim.walls()[2].velocity = -4.0;  // the lid comes down 1.6, onto the falling top grains
  phase(4000);
  sim.walls()[2].velocity = 0.0;
  phase(4000);
  sim.walls()[1].velocity = 3.0;  // the tube rises 1.2: its rim passes over the lowest grains
  phase(4000);
  sim.walls()[1].velocity = 0.0;
  phase(6000);
  r.particles = sim.particles();
  r.wall_shear = sim.export_state().wall_shear;
  return r;
}
}  // namespace

TEST_CASE("the wall pass over candidates gives the full pass's bits (floor, tube, lid, moving)") {
  for (const int threads : {1, 2}) {
    INFO("threads " << threads);
    const WallRun all = tube_run(false, threads);
    const WallRun near = tube_run(true, threads);
    const std::size_t n = all.particles.size();
    CHECK(test::bitwise_equal(all.particles, near.particles));
    REQUIRE(all.wall_shear.size() == near.wall_shear.size());
    for (std::size_t w = 0; w < all.wall_shear.size(); ++w)
      CHECK(std::memcmp(all.wall_shear[w].data(), near.wall_shear[w].data(),
                        all.wall_shear[w].size() * sizeof(double)) == 0);
    CHECK(std::memcmp(all.forces.data(), near.forces.data(),
                      all.forces.size() * sizeof(all.forces[0])) == 0);
    // the run tested what it is meant to: every wall pushed on the grains at some step,
    // some shear history was set, and the pruned pass ran where the wall was at rest
    for (std::size_t w = 0; w < 3; ++w) {
      CHECK_MESSAGE(all.touched[w], "wall " << w << " never touched a grain");
      CHECK(near.touched[w] == all.touched[w]);
    }
    bool history = false;
    for (const auto& h : all.wall_shear)
      for (double s : h) history = history || s != 0.0;
    CHECK(history);
    for (std::size_t v : all.visits) CHECK(v == n);
    CHECK(near.visits[0] < n);       // the floor, always at rest
    CHECK(near.visits[0 + 9] < n);   // the tube, at rest again in the last phase
    CHECK(near.visits[2 + 3] < n);   // the lid, stopped in the second phase
    CHECK(near.visits[1 + 6] == n);  // the tube while it rises: every particle
  }
}

TEST_CASE("wall_within decides as wall_separation does, at the tube's rims and beyond its ends") {
  // The candidate lists (wall_within) must keep every grain that the force pass
  // (wall_separation) would find in contact: the two share the geometry (beyond_ends), and
  // at reach = R they must agree on every point off the axis, exactly (no tolerance: the
  // same arithmetic on the same operands).
  core::Wall w;
  w.kind = core::WallKind::cylinder;
  w.cx = 0.3, w.cy = -0.2, w.radius = 5.0, w.zlo = 1.0, w.zhi = 9.0;
  CHECK(core::beyond_ends(w, 0.25) == -0.75);
  CHECK(core::beyond_ends(w, 4.0) == 0.0);
  CHECK(core::beyond_ends(w, 9.5) == 0.5);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> rho(3.5, 6.5), phi(0.0, 6.283185307179586), z(-1.0, 11.0),
      rad(0.4, 0.6);
  int agree_in = 0;
  for (int k = 0; k < 20000; ++k) {
    const double r = rho(rng), a = phi(rng), R = rad(rng);
    const double x = w.cx + r * std::cos(a), y = w.cy + r * std::sin(a), zz = z(rng);
    double dx, dy, dz;
    const bool contact = core::wall_separation(w, x, y, zz, R, dx, dy, dz);
    REQUIRE(core::wall_within(w, x, y, zz, R) == contact);
    agree_in += contact;
  }
  // both outcomes were exercised (4878 of the 20 000 points lie within R of the surface)
  CHECK(agree_in > 500);
  CHECK(agree_in < 19500);
}
