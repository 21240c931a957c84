// A simulation continued from its exported state (particles + SimulationState + depositor)
// is bitwise the same as one never interrupted, at 1 and 2 threads, with insertion,
// deletion and a moving wall in flight.
#include <doctest/doctest.h>

#include <cstring>
#include <string>
#include <vector>

#include "core/deletion.hpp"
#include "core/depositor.hpp"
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
  w.cfg.contact.gamma_n = 300;  // restitution ~0.46: grains stop bouncing back into the region
  w.cfg.box.lo = {-3, -3, -1};
  w.cfg.box.hi = {3, 3, 30};
  w.cfg.box.periodic = {true, true, false};
  core::Wall floor;
  core::Wall lid;  // a plane moving down slowly: its position is state too
  lid.position = 29;
  lid.velocity = -0.5;
  w.cfg.walls = {floor, lid};
  w.spec.region.lo = {-3, -3, 2};
  w.spec.region.hi = {3, 3, 8};
  w.spec.solid_fraction = 0.1;
  w.spec.count = 300;
  w.del.z_below = 0.2;  // nothing should get there, but the rule runs every check
  w.cfg.walls[1].velocity = -0.2;
  return w;
}

// Runs `checks` check intervals of 100 steps from (sim, dep).
void advance(core::Simulation& sim, core::Depositor& dep, const core::DeletionRule& del,
             int checks) {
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
        if (std::strcmp(name, nb) == 0 &&
            std::memcmp(va.data(), vb.data(), va.size() * sizeof(va[0])) != 0) {
          MESSAGE("field " << std::string(name) << " differs");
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
    advance(ref, ref_dep, w.del, 1200);

    core::Simulation a(w.cfg, core::Particles{});
    core::Depositor a_dep(w.spec, 99);
    advance(a, a_dep, w.del, 800);  // t = 8: mid-deposition, the first grains are settling
    REQUIRE(a_dep.fills() >= 1);
    REQUIRE(!a_dep.done());
    std::size_t touching = 0;  // the history being carried must exist
    for (double s0 : a.export_state().rows.s0) touching += s0 != 0.0;
    REQUIRE(touching > 20);
    // the checkpoint: copies of everything, as a file would hold them
    const core::Particles saved = a.particles();
    const core::SimulationState state = a.export_state();
    const std::string rng = a_dep.rng_state();
    core::Simulation b(w.cfg, saved, state);
    core::Depositor b_dep(w.spec, 12345);  // wrong seed on purpose: the state must override it
    b_dep.restore(a_dep.inserted(), a_dep.fills(), a_dep.next_id(), a_dep.last_insert_time(), rng);
    advance(b, b_dep, w.del, 400);
    CHECK(b.step_count() == ref.step_count());
    CHECK(b_dep.inserted() == ref_dep.inserted());
    CHECK(b.walls()[1].position == ref.walls()[1].position);
    CHECK(same(b.particles(), ref.particles()));
  }
}

TEST_CASE("a state whose neighbour list is not a half list over its rows is refused") {
  // what the force loop and the threads' ownership of the forces rely on: every partner
  // after its row and inside the list, offsets that span the pairs, one history per pair
  const World w = world(1);
  core::Simulation a(w.cfg, core::Particles{});
  core::Depositor dep(w.spec, 99);
  advance(a, dep, w.del, 300);
  const core::SimulationState good = a.export_state();
  REQUIRE(good.rows.pairs() > 10);
  std::size_t first = 0;  // the first row with a pair
  while (good.rows.offsets[first + 1] == good.rows.offsets[first]) ++first;
  const auto refused = [&](const core::SimulationState& s, const std::string& what) {
    std::string msg;
    try {
      core::Simulation b(w.cfg, a.particles(), s);
    } catch (const std::invalid_argument& e) {
      msg = e.what();
    }
    CAPTURE(msg);
    CHECK(msg.find(what) != std::string::npos);
  };
  core::Simulation ok(w.cfg, a.particles(), good);  // the untouched state is accepted
  auto s = good;
  s.rows.j[static_cast<std::size_t>(s.rows.offsets[first])] = static_cast<std::int32_t>(first);
  refused(s, "not to one after it (a half list)");  // a grain paired with itself
  s = good;
  s.rows.j.back() = static_cast<std::int32_t>(s.rows.rows());
  refused(s, "refers to row " + std::to_string(s.rows.rows()) + " of ");  // past the list
  s = good;
  s.rows.offsets.back() -= 1;
  refused(s, "offsets do not span the pair list");
  s = good;
  s.rows.offsets[first + 1] = s.rows.offsets.back() + 0;  // row `first` swallows the rest
  s.rows.offsets[first + 2] = 0;
  refused(s, "offsets decrease at row " + std::to_string(first + 1));
  s = good;
  s.rows.s1.pop_back();
  refused(s, "shear history and pair list of different lengths");
}

namespace {
// Records where each field of a SimulationState's list lives, and its name.
struct FieldAddresses {
  std::vector<const void*> where;
  std::vector<std::string> names;
  template <class T>
  void attribute(const char* name, const T& v) {
    add(name, &v);
  }
  template <class V>
  void per_particle(const char* group, const char* name, const V& v) {
    add(std::string(group) + "/" + name, &v);
  }
  template <class V>
  void dataset(const char* group, const char* name, const V& v) {
    add(std::string(group) + "/" + name, &v);
  }
  void walls(const char* group, const std::vector<core::Wall>& v) { add(group, &v); }
  template <class V>
  void per_wall(const char* group, const char* prefix, const V& v, std::size_t) {
    add(std::string(group) + "/" + prefix, &v);
  }
  void add(const std::string& name, const void* p) {
    names.push_back(name);
    where.push_back(p);
  }
};
}  // namespace

TEST_CASE("a SimulationState's field list names every member once, in the checkpoint's order") {
  // the checkpoint writer and reader iterate this list: a member left out of it would be
  // lost by a resumed run (NeighborRows::live and image are derived on restore)
  const core::SimulationState s;
  FieldAddresses f;
  s.for_each_field(f);
  const std::vector<const void*> members = {
      &s.step,         &s.time,         &s.force_rebuild, &s.setup_done, &s.prev_index,
      &s.rows.offsets, &s.rows.j,       &s.rows.s0,       &s.rows.s1,    &s.rows.s2,
      &s.reference[0], &s.reference[1], &s.reference[2],  &s.walls,      &s.wall_shear};
  CHECK(f.where == members);
  const std::vector<std::string> names = {"step",
                                          "time",
                                          "force_rebuild",
                                          "setup_done",
                                          "/prev_index",
                                          "neighbors/offsets",
                                          "neighbors/j",
                                          "neighbors/s0",
                                          "neighbors/s1",
                                          "neighbors/s2",
                                          "neighbors/reference_x",
                                          "neighbors/reference_y",
                                          "neighbors/reference_z",
                                          "walls",
                                          "walls/shear_"};
  CHECK(f.names == names);
}
