// Energy conservation of the integrator and bitwise reproducibility at fixed thread count.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "core_support.hpp"

using namespace forceline;

namespace {

// Elastic potential energy of the Hooke contacts: k_n delta^2 / 2 per overlapping pair.
double elastic_energy(const core::Simulation& sim) {
  const auto& p = sim.particles();
  const auto& nb = sim.neighbors();
  const auto& box = sim.config().box;
  double e = 0;
  for (std::size_t i = 0; i < nb.rows(); ++i)
    for (auto k = nb.offsets[i]; k < nb.offsets[i + 1]; ++k) {
      const auto j = static_cast<std::size_t>(nb.j[static_cast<std::size_t>(k)]);
      const double dx = core::separation(p.x[i], p.x[j], box.length(0), box.periodic[0]);
      const double dy = core::separation(p.y[i], p.y[j], box.length(1), box.periodic[1]);
      const double dz = core::separation(p.z[i], p.z[j], box.length(2), box.periodic[2]);
      const double d = p.radius[i] + p.radius[j] - std::sqrt(dx * dx + dy * dy + dz * dz);
      if (d > 0) e += 0.5 * sim.config().contact.kn * d * d;
    }
  return e;
}

// Max |E(t) - E(0)| / E(0) over a run of duration T for a dense cluster with no damping and
// no friction: a periodic FCC crystal of nearly equal spheres compressed by 1%, vibrating
// with random velocities far too small to open a contact. The dynamics is then smooth and
// non-chaotic, so the three dt follow the same trajectory and the error has a clean order
// (a dilute gas's contact switching adds a phase-dependent random walk per collision).
double energy_drift(double dt, double T) {
  core::SimulationConfig cfg = test::silbert_config();
  cfg.dt = dt;
  cfg.contact.gamma_n = 0;
  cfg.contact.mu = 0;
  const int cells = 3;
  const double nn = 0.99;  // nearest-neighbour distance: overlap ~0.01 d_p
  const double a = nn * std::sqrt(2.0);
  cfg.box.lo = {0, 0, 0};
  cfg.box.hi = {cells * a, cells * a, cells * a};
  cfg.box.periodic = {true, true, true};
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-1, 1);
  core::Particles p;
  const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  std::int64_t id = 1;
  for (int i = 0; i < cells; ++i)
    for (int j = 0; j < cells; ++j)
      for (int k = 0; k < cells; ++k)
        for (const auto& b : basis) {
          const double r = 0.5 * (1 + 0.002 * u(rng));
          const std::size_t q = p.add(id++, (i + b[0] + 0.25) * a, (j + b[1] + 0.25) * a,
                                      (k + b[2] + 0.25) * a, r, test::sphere_mass(r));
          p.vx[q] = 0.05 * u(rng);
          p.vy[q] = 0.05 * u(rng);
          p.vz[q] = 0.05 * u(rng);
        }
  core::Simulation sim(cfg, p);
  sim.setup();
  const double e0 = sim.kinetic_energy() + elastic_energy(sim);
  double worst = 0;
  const auto steps = static_cast<std::int64_t>(std::llround(T / dt));
  for (std::int64_t s = 0; s < steps; ++s) {
    sim.step();
    if (s % 10 == 0)
      worst = std::max(worst, std::fabs(sim.kinetic_energy() + elastic_energy(sim) - e0) / e0);
  }
  return worst;
}

}  // namespace

TEST_CASE("energy error of a dense elastic frictionless cluster shrinks as dt^2") {
  const double T = 2.5;  // 1e5 steps at the smallest dt
  const double dts[3] = {1e-4, 5e-5, 2.5e-5};
  double err[3];
  for (int k = 0; k < 3; ++k) {
    err[k] = energy_drift(dts[k], T);
    MESSAGE("dt = " << dts[k] << ": max relative energy error " << err[k]);
  }
  const double o1 = std::log2(err[0] / err[1]), o2 = std::log2(err[1] / err[2]);
  MESSAGE("observed orders " << o1 << ", " << o2);
  // velocity Verlet is symplectic and second order: its energy error is a bounded
  // oscillation of size ~ (omega dt)^2; +-0.1 allows the higher-order share at dt = 1e-4
  CHECK(o1 == doctest::Approx(2.0).epsilon(0.05));
  CHECK(o2 == doctest::Approx(2.0).epsilon(0.05));
}

namespace {

// Grains dropped on a floor in a periodic box: a tall one (the rows split across z at every
// thread count), or a wide low one, packed closer (split across y at 2 and 3 threads:
// CellGrid::build); `touching` gets the number of touching pairs at the end.
core::Particles deposit_run(int threads, bool wide = false, std::int64_t* touching = nullptr) {
  core::SimulationConfig cfg = test::silbert_config();
  cfg.gravity = {0, 0, wide ? -20.0 : -1.0};  // the wide bed has landed by the end
  if (wide) cfg.contact.gamma_n = 500;        // and, damped harder, stays down
  cfg.threads = threads;
  cfg.box.lo = {0, 0, -1};
  cfg.box.hi = wide ? std::array<double, 3>{22, 22, 6} : std::array<double, 3>{10, 10, 30};
  cfg.box.periodic = {true, true, false};
  core::Wall floor;
  cfg.walls = {floor};
  core::Simulation sim(cfg, wide ? test::lattice_cluster(18, 18, 3, 1.2, 0.2, 7, {0, 0, 0.6})
                                 : test::lattice_cluster(8, 8, 10, 1.25, 0.5, 7, {0, 0, 1.0}));
  sim.run(wide ? 12000 : 3000);
  if (touching) {
    *touching = 0;
    for (const auto l : sim.neighbors().live) *touching += l;
  }
  return sim.particles();
}

double max_z_difference(const core::Particles& a, const core::Particles& b) {
  double worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::size_t k = test::index_of(b, a.id[i]);
    worst = std::max(worst, std::fabs(a.z[i] - b.z[k]));
  }
  return worst;
}

}  // namespace

TEST_CASE("same input and thread count give bitwise the same state (1, 2 and 3 threads)") {
  // 3 threads: the middle one both receives the first's forces on its particles and sends
  // its own to the last's (Simulation::pair_forces' buffers past a thread's rows)
  for (int threads : {1, 2, 3}) {
    const core::Particles a = deposit_run(threads);
    const core::Particles b = deposit_run(threads);
    CHECK_MESSAGE(test::bitwise_equal(a, b), "threads = " << threads);
  }
  // 1 and 2 threads sum forces in a different order: equal to round-off, not bitwise
  const core::Particles a = deposit_run(1);
  for (int threads : {2, 3}) {
    const double worst = max_z_difference(a, deposit_run(threads));
    MESSAGE("max |z(1 thread) - z(" << threads << " threads)| after 3000 steps: " << worst);
    CHECK(worst < 1e-6);  // chaotic growth of round-off over 0.3 time units stays tiny
  }
}

TEST_CASE(
    "a wide low bed, its rows cut across a periodic axis, repeats bitwise and moves as at 1 "
    "thread") {
  // Cut across y, a thread's rows have partners on both sides of its range, the far ones
  // across the wrap (Simulation::pair_forces buffers those and skips the gap between): a
  // partner's force lost or added twice there would move its grain by far more than 1e-6.
  std::int64_t touching = 0;
  const core::Particles a = deposit_run(1, true, &touching);
  MESSAGE("wide bed: " << touching << " touching pairs among " << a.size() << " grains at the end");
  REQUIRE(touching > 300);  // a bed in contact, not a gas of binary collisions
  for (int threads : {2, 3}) {
    const core::Particles b = deposit_run(threads, true);
    CHECK_MESSAGE(test::bitwise_equal(b, deposit_run(threads, true)), "threads = " << threads);
    const double worst = max_z_difference(a, b);
    MESSAGE("wide bed: max |z(1 thread) - z(" << threads << " threads)|: " << worst);
    CHECK(worst < 1e-6);  // the same bound as on the tall box above
  }
}

TEST_CASE("a sparse gas (fewer listed pairs than n / 4) gives 1 and 3 threads the same motion") {
  // Simulation::pack_particles packs only the rows with pairs and their partners when the
  // list is that sparse, each thread the partners in its own row range. A record it failed
  // to pack would be stale (a position v dt or more off, a contact missed or misplaced),
  // which moves grains by far more than the round-off by which 1 and 3 threads differ.
  const auto gas = [](int threads, std::int64_t& sparse_contact_samples) {
    core::SimulationConfig cfg = test::silbert_config();
    cfg.gravity = {0, 0, 0};
    cfg.threads = threads;
    cfg.box.lo = {0, 0, 0};
    cfg.box.hi = {17.6, 17.6, 17.6};
    cfg.box.periodic = {true, true, true};
    // 512 grains 2.2 apart moving at up to 1 in each direction: solid fraction 0.05
    core::Simulation sim(cfg, test::lattice_cluster(8, 8, 8, 2.2, 1.0, 13));
    sparse_contact_samples = 0;
    for (int chunk = 0; chunk < 200; ++chunk) {
      sim.run(100);
      const auto& rows = sim.neighbors();
      std::int64_t touching = 0;
      for (const auto l : rows.live) touching += l;
      if (4 * rows.pairs() < sim.particles().size() && touching > 0) ++sparse_contact_samples;
    }
    return sim.particles();
  };
  std::int64_t samples1 = 0, samples3 = 0;
  const core::Particles a = gas(1, samples1);
  const core::Particles b = gas(3, samples3);
  MESSAGE("samples with a sparse list and a contact: " << samples1 << " (1 thread), " << samples3
                                                       << " (3 threads) of 200");
  // the run tested what it is meant to: contacts while the list was sparse (65 of the 200
  // samples when written; fewer than 30 would mean the gas no longer tests this path)
  REQUIRE(samples1 >= 30);
  double worst = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::size_t k = test::index_of(b, a.id[i]);
    for (const auto& [u, v] : {std::pair{&a.x, &b.x}, std::pair{&a.y, &b.y}, std::pair{&a.z, &b.z}})
      worst = std::max(worst, std::fabs((*u)[i] - (*v)[k]));
  }
  MESSAGE("max position difference, 1 against 3 threads, after 20000 steps: " << worst);
  CHECK(worst < 1e-9);
}

TEST_CASE("the most energetic grain is ranked by the energy the static test reads") {
  // a spinning grain (all of its energy rotational), a slower sliding one and a frozen
  // base grain moving faster than either (frozen grains are never counted)
  core::Particles p;
  const double r = 0.5, m = test::sphere_mass(r);
  p.add(1, 0, 0, 0, r, m);
  p.wz[0] = 4.0;  // I w^2 / 2 = 0.2 m r^2 w^2 = 0.8 m
  p.add(2, 2, 0, 0, r, m);
  p.vx[1] = 0.6;  // m v^2 / 2 = 0.18 m
  p.wy[1] = 0.4;  // 0.2 m r^2 w^2 = 0.008 m
  p.add(3, 4, 0, 0, r, m, 1, core::kFrozen);
  p.vx[2] = 10.0;
  // the kinetic energies, written out (core::Simulation::kinetic_energy is what is tested)
  const double rot1 = 0.2 * m * r * r * 16, tr2 = 0.5 * m * 0.36, rot2 = 0.2 * m * r * r * 0.16;
  const auto total = core::most_energetic(p);
  CHECK(total.index == 0);
  CHECK(total.share == doctest::Approx(rot1 / (rot1 + tr2 + rot2)).epsilon(1e-14));
  CHECK(total.rotational_share == 1.0);
  // under the translational test the spinning grain holds none of it
  const auto translational = core::most_energetic(p, true);
  CHECK(translational.index == 1);
  CHECK(translational.share == 1.0);
  CHECK(translational.rotational_share == doctest::Approx(rot2 / (tr2 + rot2)).epsilon(1e-14));
}
