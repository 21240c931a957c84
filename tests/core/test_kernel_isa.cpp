// The two builds of the pair force and integrator loops (core/kernel_isa.hpp): the AVX-512 one
// chosen at run time must give the bits of the generic one, in every instantiation the engine runs,
// and a request that cannot be met must be refused by name.
#include <doctest/doctest.h>

#include <cstdlib>
#include <cstring>
#include <string>

#include "core/bumpy_wall.hpp"
#include "core_support.hpp"

using namespace forceline;

namespace {

// FORCELINE_REQUIRE_AVX512=1 (.ci/run sets it where the CPU has AVX-512) turns the skip
// into a failure.
bool avx512_required() {
  const char* e = std::getenv("FORCELINE_REQUIRE_AVX512");
  return e != nullptr && std::string(e) == "1";
}

struct Run {
  core::Particles particles;
  core::SimulationState state;
  std::vector<core::Contact> contacts;
  core::KernelIsa ran = core::KernelIsa::automatic;  // the loops the simulation ran
};

// Grains rained onto a bumpy base in a box periodic in x and y, with a flat floor under the
// base: frozen partners (m_eff = m_i), periodic images, walls, polydispersity, friction at
// its Coulomb cap while the bed forms, and history carried through neighbour rebuilds.
Run rain(core::KernelIsa kernel, core::ContactLaw law, bool rescale, int threads, bool guard) {
  core::SimulationConfig cfg = test::silbert_config(law);
  cfg.gravity = {0, 0, -5};  // with gamma_n 500 (restitution ~0.25): a bed by t ~ 2
  cfg.threads = threads;
  cfg.guard = guard;
  cfg.kernel = kernel;
  cfg.contact.rescale_history = rescale;
  cfg.box.lo = {0, 0, -1};
  cfg.box.hi = {9, 9, 30};
  cfg.box.periodic = {true, true, false};
  cfg.walls = {core::Wall{}};  // the floor z = 0 (grains that pass the base's periodic seam)
  cfg.contact.gamma_n = 500;
  core::Particles p = test::lattice_cluster(7, 7, 6, 1.25, 0.3, 11, {0, 0, 1.0});
  for (double& vz : p.vz) vz -= 1.0;
  std::int64_t next_id = 1000;
  core::add_bumpy_base(p, 1.0, 0, 9, 0, 9, 0, false, next_id);
  core::Simulation sim(cfg, std::move(p));
  sim.run(20000);
  sim.evaluate_contacts();  // the recording evaluation (generic in both)
  return {sim.particles(), sim.export_state(), sim.contacts(), sim.kernel_isa()};
}

bool same_bytes(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

}  // namespace

TEST_CASE(
    "the AVX-512 pair and integrator loops give the generic loops' bits (Hooke, Hertz, 1 and 2 "
    "threads)") {
  if (!core::avx512_kernels_available()) {
    if (avx512_required()) FAIL("no AVX-512 loops here but FORCELINE_REQUIRE_AVX512=1");
    MESSAGE("SKIPPED: this build or CPU has no AVX-512 loops (core/kernel_isa.hpp)");
    return;
  }
  struct Case {
    core::ContactLaw law;
    bool rescale;
    int threads;
    bool guard;
  };
  for (const Case c : {Case{core::ContactLaw::hooke, false, 1, true},
                       Case{core::ContactLaw::hooke, false, 2, false},
                       Case{core::ContactLaw::hertz, false, 2, true},
                       Case{core::ContactLaw::hertz, true, 1, false}}) {
    INFO("law " << (c.law == core::ContactLaw::hertz ? "hertz" : "hooke") << ", rescale "
                << c.rescale << ", threads " << c.threads << ", guard " << c.guard);
    const Run g = rain(core::KernelIsa::generic, c.law, c.rescale, c.threads, c.guard);
    const Run v = rain(core::KernelIsa::avx512, c.law, c.rescale, c.threads, c.guard);
    // each run ran the loops asked for (else the comparison below compares a build with itself)
    REQUIRE(g.ran == core::KernelIsa::generic);
    REQUIRE(v.ran == core::KernelIsa::avx512);
    // the run did what it is meant to test: a bed (~500 contacts among 379 grains at the
    // end, measured), not a gas of binary collisions
    REQUIRE(g.contacts.size() > g.particles.size());
    CHECK(test::bitwise_equal(g.particles, v.particles));
    CHECK(same_bytes(g.state.rows.s0, v.state.rows.s0));
    CHECK(same_bytes(g.state.rows.s1, v.state.rows.s1));
    CHECK(same_bytes(g.state.rows.s2, v.state.rows.s2));
    CHECK(g.state.rows.live == v.state.rows.live);
    CHECK(g.contacts.size() == v.contacts.size());
  }
}

TEST_CASE(
    "a pair kernel that cannot run here, or an unknown FORCELINE_KERNEL, is refused by name") {
  ::unsetenv("FORCELINE_KERNEL");
  CHECK(core::resolve_kernel_isa(core::KernelIsa::generic) == core::KernelIsa::generic);
  const core::KernelIsa automatic = core::resolve_kernel_isa(core::KernelIsa::automatic);
  CHECK(automatic ==
        (core::avx512_kernels_available() ? core::KernelIsa::avx512 : core::KernelIsa::generic));
  if (!core::avx512_kernels_available())
    CHECK_THROWS_WITH_AS(core::resolve_kernel_isa(core::KernelIsa::avx512),
                         doctest::Contains("avx512 pair kernel"), std::invalid_argument);
  ::setenv("FORCELINE_KERNEL", "generic", 1);
  CHECK(core::resolve_kernel_isa(core::KernelIsa::automatic) == core::KernelIsa::generic);
  ::setenv("FORCELINE_KERNEL", "sse9", 1);
  CHECK_THROWS_WITH_AS(core::resolve_kernel_isa(core::KernelIsa::automatic),
                       "FORCELINE_KERNEL=sse9: expected generic, avx512 or auto",
                       std::invalid_argument);
  // an explicit request in the configuration is not overridden by the environment
  CHECK(core::resolve_kernel_isa(core::KernelIsa::generic) == core::KernelIsa::generic);
  ::unsetenv("FORCELINE_KERNEL");
}
