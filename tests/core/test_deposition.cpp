// Bodies, deposition regions, deletion and the static-state stop (SPEC sections 2-4).
#include <doctest/doctest.h>

#include <cmath>

#include "core/bumpy_wall.hpp"
#include "core/deletion.hpp"
#include "core/depositor.hpp"
#include "core/static_state.hpp"
#include "core_support.hpp"

using namespace forceline;

namespace {

// Smallest centre distance minus the radii over all pairs (N^2): < 0 means an overlap.
double min_gap(const core::Particles& p, const core::Box& box) {
  double g = 1e300;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double dx = core::separation(p.x[i], p.x[j], box.length(0), box.periodic[0]);
      const double dy = core::separation(p.y[i], p.y[j], box.length(1), box.periodic[1]);
      const double dz = core::separation(p.z[i], p.z[j], box.length(2), box.periodic[2]);
      g = std::min(g, std::sqrt(dx * dx + dy * dy + dz * dz) - p.radius[i] - p.radius[j]);
    }
  return g;
}

core::SimulationConfig deposit_config() {
  core::SimulationConfig c = test::silbert_config();
  c.gravity = {0, 0, -1};
  c.box.lo = {-12, -12, -1};
  c.box.hi = {12, 12, 40};
  return c;
}

}  // namespace

TEST_CASE("insertion is overlap-free (N^2) and reaches the target fraction within 5%") {
  struct Case {
    core::Region region;
    double fraction;
    bool planar;
    bool periodic;
  };
  core::Region cyl;
  cyl.shape = core::RegionShape::cylinder;
  cyl.r_out = 7;
  cyl.lo[2] = 10;
  cyl.hi[2] = 30;
  core::Region cub;
  cub.lo = {-12, -12, 5};
  cub.hi = {12, 12, 15};  // spans the whole periodic x-y period
  core::Region ann;
  ann.shape = core::RegionShape::annulus;
  ann.r_in = 4;
  ann.r_out = 9;
  ann.lo[2] = 2;
  ann.hi[2] = 12;
  core::Region thin;
  thin.lo = {-10, -0.5, 5};
  thin.hi = {10, 0.5, 30};
  // the paper's fractions (SPEC section 4): 0.1 funnel, 0.01 rained, 0.2 (area) in 2-D
  const Case cases[] = {{cyl, 0.1, false, false},
                        {cub, 0.01, false, true},
                        {ann, 0.1, false, false},
                        {thin, 0.2, true, false}};
  for (const auto& c : cases) {
    core::SimulationConfig cfg = deposit_config();
    cfg.box.periodic = {c.periodic, c.periodic, false};
    // particles already below and across the region's lower edge must be avoided too
    core::Particles p = test::lattice_cluster(
        8, c.planar ? 1 : 8, 2, 1.3, 0.0, 9, {-5.2, c.planar ? -0.65 : -5.2, c.region.lo[2] - 1.5});
    if (c.planar)
      for (std::size_t i = 0; i < p.size(); ++i) p.y[i] = 0;
    core::Simulation sim(cfg, p);
    core::DepositionSpec spec;
    spec.region = c.region;
    spec.solid_fraction = c.fraction;
    spec.planar = c.planar;
    spec.count = 100000;
    core::Depositor dep(spec, 5);
    dep.set_next_id(10000);
    // the region holds some of the lattice: it is not drained, so nothing is inserted
    const bool occupied = dep.region_occupied(sim);
    if (occupied) CHECK(dep.step(sim) == 0);
    // move the lattice out of the way of the drain test and fill directly
    for (std::size_t i = 0; i < sim.particles().size(); ++i) sim.particles().z[i] -= 2.0;
    REQUIRE(!dep.region_occupied(sim));
    const std::size_t added = dep.step(sim);
    MESSAGE("fraction " << c.fraction << ": inserted " << added << ", reached "
                        << dep.last_fill_fraction());
    CHECK(added > 0);
    CHECK(min_gap(sim.particles(), cfg.box) >= 0.0);
    // random sequential addition reaches these fractions easily; the last sphere overshoots
    // the target by at most one particle volume
    CHECK(dep.last_fill_fraction() == doctest::Approx(c.fraction).epsilon(0.05));
    for (std::size_t i = 0; i < sim.particles().size(); ++i)
      if (sim.particles().id[i] >= 10000) {
        const auto& q = sim.particles();
        CHECK(c.region.contains(q.x[i], q.y[i], q.z[i], q.radius[i], c.planar));
        if (c.planar) CHECK(q.y[i] == 0.0);
      }
  }
}

TEST_CASE("a sphere comes to rest in a hollow of the bumpy base at the analytic height") {
  core::SimulationConfig cfg = deposit_config();
  // frictionless: with friction the tangential springs left by the landing carry part of the
  // weight and the rest height is history-dependent at the level of the elastic sag
  cfg.contact.mu = 0;
  core::Particles p;
  std::int64_t id = 1;
  core::add_bumpy_base(p, 0.0, -4, 4, -4, 4, 0, false, id);
  // the hollow between three touching base spheres (0,0), (1,0), (1/2, sqrt3/2): centroid
  const double hx0 = -4 + 0.5, hy0 = -4 + 0.5;  // first base sphere
  const double cx = hx0 + 4 + 0.5, cy = hy0 + 4 * std::sqrt(3.0) / 2 + std::sqrt(3.0) / 6;
  p.add(id++, cx, cy, -0.5 + std::sqrt(2.0 / 3.0) + 0.01, 0.5, 1.0);  // dropped from 0.01
  core::Simulation sim(cfg, p);
  sim.run(60000);
  const std::size_t k = test::index_of(sim.particles(), id - 1);
  // tetrahedral stacking of equal spheres: centre sqrt(2/3) d above the base centres (which
  // are at -d/2), less the elastic sag: three contacts at cos(theta) = sqrt(2/3) each carry
  // m g / (3 cos theta), so delta = m g / (3 k_n cos theta) and the sag is delta / cos theta
  const double cos_t = std::sqrt(2.0 / 3.0);
  const double sag = 1.0 / (3 * cfg.contact.kn * cos_t) / cos_t;
  const double expected = -0.5 + cos_t - sag;
  MESSAGE("rest height " << sim.particles().z[k] << ", analytic " << expected);
  CHECK(sim.particles().x[k] == doctest::Approx(cx).epsilon(1e-9));
  // residual motion after 6 time units at gamma_n = 50 is far below 1e-9 d_p
  CHECK(std::fabs(sim.particles().z[k] - expected) < 1e-9);
}

TEST_CASE("deletion removes exactly the particles outside the disk") {
  core::SimulationConfig cfg = deposit_config();
  core::Particles p = test::lattice_cluster(12, 12, 2, 1.3, 0.0, 3, {-7.8, -7.8, 1});
  p.flags[0] = core::kFrozen;
  p.x[0] = 9.5;  // a frozen particle outside is never deleted
  core::Simulation sim(cfg, p);
  core::DeletionRule rule;
  rule.radial = true;
  rule.radius = 5.0;
  std::size_t expect = 0;
  std::vector<std::int64_t> kept;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!p.frozen(i) && std::hypot(p.x[i], p.y[i]) > 5.0)
      ++expect;
    else
      kept.push_back(p.id[i]);
  }
  CHECK(core::apply_deletion(sim, rule) == expect);
  REQUIRE(sim.particles().size() == kept.size());
  for (std::size_t i = 0; i < kept.size(); ++i) CHECK(sim.particles().id[i] == kept[i]);
  sim.run(10);  // the neighbour list and history follow the compaction
  CHECK(sim.particles().size() == kept.size());
}

TEST_CASE("the static-state stop does not fire at the turning point of an oscillating sphere") {
  for (double gamma_n : {0.0, 50.0}) {
    core::SimulationConfig cfg = deposit_config();
    cfg.contact.gamma_n = gamma_n;
    core::Wall floor;
    cfg.walls = {floor};
    core::Particles p;
    p.add(1, 0, 0, 0.5 + 0.05, 0.5, 1.0);  // dropped from 0.05 d_p: bounces
    core::Simulation sim(cfg, p);
    core::StaticStateDetector detector;
    double fired = -1;
    int near_zero = 0;  // samples at which the KE alone was under the threshold
    for (int s = 0; s < 100000 && fired < 0; ++s) {
      sim.step();
      const double ke = sim.kinetic_energy();
      near_zero += ke < 1e-10;
      if (detector.update(sim.time(), ke, true)) fired = sim.time();
    }
    MESSAGE("gamma_n " << gamma_n << ": fired at " << fired << "; KE samples under threshold "
                       << near_zero);
    if (gamma_n == 0) {
      CHECK(near_zero > 0);  // it does pass through the turning points...
      CHECK(fired < 0);      // ...but a single crossing never stops the run
    } else {
      CHECK(fired > 1.0);  // damped: it settles and the window then closes
    }
  }
}

TEST_CASE("2-D particles keep y = 0 and v_y = 0 while they pile up") {
  core::SimulationConfig cfg = deposit_config();
  cfg.box.lo = {-12, -1, -1};
  cfg.box.hi = {12, 1, 40};
  core::Particles p;
  std::int64_t id = 1;
  core::add_bumpy_base(p, 0.0, -10, 10, 0, 0, 0, true, id);
  core::Simulation sim(cfg, p);
  core::DepositionSpec spec;
  spec.region.lo = {-5, -0.5, 12};
  spec.region.hi = {5, 0.5, 25};
  spec.solid_fraction = 0.2;
  spec.planar = true;
  spec.count = 150;
  core::Depositor dep(spec, 2);
  dep.set_next_id(id);
  for (int s = 0; s < 250000 && !dep.done(); ++s) {
    if (s % 100 == 0) dep.step(sim);
    sim.step();
  }
  sim.run(20000);
  CHECK(dep.inserted() == 150);
  CHECK(dep.fills() >= 2);  // the region drained and was refilled
  const auto& q = sim.particles();
  for (std::size_t i = 0; i < q.size(); ++i) {
    CHECK(q.y[i] == 0.0);
    CHECK(q.vy[i] == 0.0);
    CHECK(q.wx[i] == 0.0);
    CHECK(q.wz[i] == 0.0);
  }
}

TEST_CASE("grains in the peripheral tube flow out under the rising rim, none through its wall") {
  // a tube of radius 4 standing on the floor holds a column; it is lifted at 0.8
  core::SimulationConfig cfg = deposit_config();
  core::Wall floor;
  core::Wall tube;
  tube.kind = core::WallKind::cylinder;
  tube.radius = 4.0;
  tube.zlo = 0.0;
  tube.zhi = 30.0;
  tube.mu = 0.5;
  cfg.walls = {floor, tube};
  // the lattice's corner grains start up to 0.15 d_p into the tube: past the blow-up
  // guard's default 0.1 (they are pushed in during the settling)
  cfg.max_overlap = 0.2;
  core::Particles p = test::lattice_cluster(5, 5, 8, 1.25, 0.0, 4, {-3.125, -3.125, 0.2});
  core::Simulation sim(cfg, p);
  sim.run(20000);  // settle inside the tube
  for (std::size_t i = 0; i < sim.particles().size(); ++i)
    REQUIRE(std::hypot(sim.particles().x[i], sim.particles().y[i]) < 4.0);
  sim.walls()[1].velocity = 0.8;
  bool crossed = false;
  for (int s = 0; s < 60000; ++s) {
    sim.step();
    if (s % 50) continue;
    const auto& q = sim.particles();
    const auto& w = sim.walls()[1];
    for (std::size_t i = 0; i < q.size(); ++i) {
      const double rho = std::hypot(q.x[i], q.y[i]);
      // a centre outside the tube at a height where the wall is: it went through the wall
      if (rho > w.radius && q.z[i] > w.zlo + q.radius[i]) crossed = true;
    }
  }
  std::size_t outside = 0;
  for (std::size_t i = 0; i < sim.particles().size(); ++i)
    outside += std::hypot(sim.particles().x[i], sim.particles().y[i]) > 4.0;
  MESSAGE(outside << " of " << sim.particles().size() << " grains flowed out under the rim");
  CHECK(!crossed);
  CHECK(outside > sim.particles().size() / 4);
}
