// The blow-up guards (core/simulation.cpp, simulation_forces.cpp): a non-finite position
// and an overlap beyond max_overlap (between two grains, or a grain and a wall) stop the run
// with a SimulationError naming the step, the particles and the cause, at 1 and 2 threads; with
// the guard off (for the benchmark only) the same overlap passes.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <string>

#include "core/simulation.hpp"
#include "core_support.hpp"

using namespace forceline;

namespace {

std::string error_of(core::Simulation& sim, std::int64_t steps) {
  try {
    sim.run(steps);
  } catch (const core::SimulationError& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// Two unit spheres on the x axis, centres `gap` + 1 apart, closing at relative speed 2 v.
core::Particles pair(double gap, double v) {
  core::Particles p;
  const double r = 0.5, m = test::sphere_mass(r);
  p.add(1, -0.5 * (1 + gap), 0, 0, r, m);
  p.add(2, 0.5 * (1 + gap), 0, 0, r, m);
  p.vx[0] = v;
  p.vx[1] = -v;
  return p;
}

}  // namespace

TEST_CASE("a NaN velocity stops the run at the step it reaches a position, naming the particle") {
  for (int threads : {1, 2}) {
    CAPTURE(threads);
    core::SimulationConfig c = test::silbert_config();
    c.threads = threads;
    core::Simulation sim(c, test::lattice_cluster(3, 3, 3, 1.5, 0.1, 11));
    sim.run(5);
    auto& p = sim.particles();
    const std::size_t i = test::index_of(p, 14);
    REQUIRE(i < p.size());
    p.vz[i] = std::numeric_limits<double>::quiet_NaN();
    // the next step's drift makes z NaN and the neighbour check sees it at once
    const std::string m = error_of(sim, 3);
    MESSAGE(m);
    CHECK(contains(m, "step 5: particle id 14 has a non-finite position"));
    CHECK(contains(m, "blew up"));
  }
}

TEST_CASE("two grains driven into each other past max_overlap: step, both ids and the cause") {
  for (int threads : {1, 2}) {
    CAPTURE(threads);
    core::SimulationConfig c = test::silbert_config();
    c.threads = threads;
    c.dt = 0.02;  // one step moves each grain by v dt = 0.2: a 0.35 overlap after one step
    core::Simulation sim(c, pair(0.05, 10.0));
    const std::string m = error_of(sim, 5);
    MESSAGE(m);
    CHECK(contains(m, "step 0: overlap 0.35"));
    CHECK(contains(m, "between particles id"));
    CHECK((contains(m, "id 1 and id 2") || contains(m, "id 2 and id 1")));
    CHECK(contains(m, "exceeds the guard 0.1 d_p"));
    CHECK(contains(m, "time step too large"));
  }
}

TEST_CASE("the pair guard finds the one deep overlap in a cluster at 1 and 2 threads") {
  for (int threads : {1, 2}) {
    CAPTURE(threads);
    core::SimulationConfig c = test::silbert_config();
    c.threads = threads;
    // a loose lattice (spacing 1.5 > 1.2 + jitter: no contacts) and one grain of radius
    // 0.5 placed 0.3 from the centre of grain 30 (radius >= 0.4): an overlap >= 0.6 with
    // it, none with the next grain (>= 1.1 away, radii <= 0.6 + 0.5)
    core::Particles p = test::lattice_cluster(4, 4, 4, 1.5, 0.0, 3);
    const std::size_t k = test::index_of(p, 30);
    p.add(1000, p.x[k] + 0.3, p.y[k], p.z[k], 0.5, test::sphere_mass(0.5));
    core::Simulation sim(c, std::move(p));
    const std::string m = error_of(sim, 1);
    MESSAGE(m);
    CHECK((contains(m, "id 30 and id 1000") || contains(m, "id 1000 and id 30")));
    CHECK(contains(m, "step 0: overlap"));
  }
}

TEST_CASE("a grain driven into a wall past max_overlap names the particle and the wall") {
  for (int threads : {1, 2}) {
    CAPTURE(threads);
    core::SimulationConfig c = test::silbert_config();
    c.threads = threads;
    c.dt = 0.01;
    core::Wall floor;
    floor.name = "floor";
    floor.axis = 2;
    floor.position = 0.0;
    c.walls = {floor};
    core::Particles p;
    p.add(7, 0, 0, 0.52, 0.5, test::sphere_mass(0.5));
    p.vz[0] = -20.0;  // 0.2 per step: 0.18 into the floor after one
    core::Simulation sim(c, std::move(p));
    const std::string m = error_of(sim, 3);
    MESSAGE(m);
    CHECK(contains(m, "step 0: overlap 0.18"));
    CHECK(contains(m, "particle id 7 and wall 'floor' exceeds the guard 0.1 d_p"));
  }
}

TEST_CASE("with the guard off (benchmarks only) the same overlap passes and is not tracked") {
  core::SimulationConfig c = test::silbert_config();
  c.dt = 0.02;
  c.guard = false;
  core::Simulation sim(c, pair(0.05, 10.0));
  CHECK(error_of(sim, 1).empty());
  CHECK(sim.max_overlap() == 0.0);
  // on: the same state is caught, and the overlap is reported
  c.guard = true;
  c.max_overlap = 1.0;
  core::Simulation on(c, pair(0.05, 10.0));
  CHECK(error_of(on, 1).empty());
  CHECK(on.max_overlap() == doctest::Approx(0.35).epsilon(1e-9));  // 0.05 gap - 2 x 0.2 drift
}
