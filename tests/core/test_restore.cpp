// A simulation continued from its exported state (particles + DynamicState + depositor)
// is bitwise the same as one never interrupted, at 1 and 2 threads, with insertion,
// deletion and a moving wall in flight.
#include <doctest/doctest.h>

#include <cstring>

#include "core/deposition.hpp"
#include "core_support.hpp"

using namespace forceline;

namespace {

struct World {
  core::SimulationConfig cfg;
  core::DepositionSpec spec;
  core::DeletionRule del;
};

World world(int threads) {
  World w;
  w.cfg = test::silbert_config();
  w.cfg.gravity = {0, 0, -1};
  w.cfg.threads = threads;
  w.cfg.box.lo = {-6, -6, -1};
  w.cfg.box.hi = {6, 6, 30};
  w.cfg.box.periodic = {true, true, false};
  core::Wall floor;
  core::Wall lid;  // a plane moving down slowly: its position is state too
  lid.position = 29;
  lid.velocity = -0.5;
  w.cfg.walls = {floor, lid};
  w.spec.region.lo = {-6, -6, 8};
  w.spec.region.hi = {6, 6, 14};
  w.spec.solid_fraction = 0.05;
  w.spec.count = 300;
  w.del.z_below = 0.2;  // nothing should get there, but the rule runs every check
  return w;
}

// Runs `checks` check intervals of 100 steps from (sim, dep).
void advance(core::Simulation& sim, core::Depositor& dep, const core::DeletionRule& del, int checks) {
  for (int c = 0; c < checks; ++c) {
    dep.update_release(sim);
    dep.step(sim);
    core::apply_deletion(sim, del);
    sim.run(100);
  }
}

bool same(const core::Particles& a, const core::Particles& b) {
  if (a.size() != b.size()) return false;
  bool eq = true;
  a.for_each_field([&](const char* name, const auto& va, bool) {
    b.for_each_field([&](const char* nb, const auto& vb, bool) {
      if constexpr (std::is_same_v<std::decay_t<decltype(va)>, std::decay_t<decltype(vb)>>)
        if (std::strcmp(name, nb) == 0 && std::memcmp(va.data(), vb.data(), va.size() * sizeof(va[0])) != 0) {
          MESSAGE("field " << name << " differs");
          eq = false;
        }
    });
  });
  return eq;
}

}  // namespace

TEST_CASE("continuing from an exported state is bitwise identical to an uninterrupted run") {
  for (int threads : {1, 2}) {
    CAPTURE(threads);
    const World w = world(threads);
    core::Simulation ref(w.cfg, core::Particles{});
    core::Depositor ref_dep(w.spec, 99);
    advance(ref, ref_dep, w.del, 60);

    core::Simulation a(w.cfg, core::Particles{});
    core::Depositor a_dep(w.spec, 99);
    advance(a, a_dep, w.del, 23);  // mid-deposition: the region has been refilled
    REQUIRE(a_dep.fills() >= 1);
    REQUIRE(!a_dep.done());
    // the checkpoint: copies of everything, as a file would hold them
    const core::Particles saved = a.particles();
    const core::DynamicState state = a.export_state();
    const std::string rng = a_dep.rng_state();
    core::Simulation b(w.cfg, saved, state);
    core::Depositor b_dep(w.spec, 12345);  // wrong seed on purpose: the state must override it
    b_dep.restore(a_dep.inserted(), a_dep.fills(), a_dep.next_id(), a_dep.last_insert_time(), rng);
    advance(b, b_dep, w.del, 37);
    CHECK(b.step_count() == ref.step_count());
    CHECK(b_dep.inserted() == ref_dep.inserted());
    CHECK(b.walls()[1].position == ref.walls()[1].position);
    CHECK(same(b.particles(), ref.particles()));
  }
}
