// `forceline measure`: a packing written as a dump and read back gives the same measures
// (N, packing fraction, coordination with and without rattlers, angle of repose) as the
// packing measured in memory, through the library and through the binary.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include "ensemble/measures.hpp"
#include "ensemble/state_file.hpp"
#include "ensemble_support.hpp"
#include "interop/dump_simulation.hpp"
#include "interop/lammps_dump.hpp"

using namespace forceline;

namespace {

// A small 3-D pile experiment: bumpy disk of radius 5, deletion off its rim.
nlohmann::json small_pile() {
  return nlohmann::json::parse(R"({
    "name": "small_pile", "geometry": "pile", "dimension": 3, "seed": 2,
    "box": {"lo": [-7, -7, -2], "hi": [7, 7, 14], "periodic": [false, false, false]},
    "bumpy_base": {"top": 0, "x": [-5, 5], "y": [-5, 5], "disk_radius": 5},
    "deposition": {"region": {"shape": "cylinder", "centre": [0, 0], "radius": 1.5, "z": [9, 12]},
                   "solid_fraction": 0.1, "diameter": [0.8, 1.2], "count": 100},
    "deletion": {"radius": 5, "z_below": -1},
    "stop": {"max_time": 10}
  })");
}

// A cone of grains on a simple cubic lattice of spacing 0.98 (overlaps of 0.02 d_p between
// neighbours), columns of 8 - r layers (tall enough for the packing-fraction probe), positions and
// sizes perturbed by irrational amounts so the dump's 17 digits are exercised, plus one free grain
// with no contact (a rattler).
core::Particles known_packing(const ensemble::Experiment& e, double apex_layers = 8) {
  std::int64_t id = 1;
  core::Particles p = ensemble::initial_particles(e, id);
  const double a = 0.98;
  int k = 0;
  for (int ix = -4; ix <= 4; ++ix)
    for (int iy = -4; iy <= 4; ++iy) {
      const double x = ix * a, y = iy * a, r = std::hypot(x, y);
      if (r > 4.2) continue;
      const int layers = std::max(1, static_cast<int>(std::lround(apex_layers - r)));
      for (int iz = 0; iz < layers; ++iz, ++k) {
        const double jitter = 1e-4 * std::sin(1.0 + k);
        const double rad = 0.5 + 1e-5 * std::cos(2.0 + k);
        const std::size_t i = p.add(id++, x + jitter, y - jitter, 0.48 + iz * a + jitter, rad,
                                    8 * rad * rad * rad, 1, 0);
        p.vx[i] = 1e-7 * std::sin(3.0 + k);
        p.wz[i] = 1e-7 * std::cos(4.0 + k);
      }
    }
  p.add(id++, -4.5, -2.0, 6.0, 0.45, 8 * 0.45 * 0.45 * 0.45, 1, 0);  // rattler, no contact
  return p;
}

void check_same(const ensemble::PackingReport& a, const ensemble::PackingReport& b) {
  CHECK(a.mobile == b.mobile);
  CHECK(a.frozen == b.frozen);
  CHECK(a.coordination.contacts == b.coordination.contacts);
  // the dump holds every double to 17 digits, which round-trips exactly: equal, not close
  CHECK(std::memcmp(&a.solid_fraction, &b.solid_fraction, sizeof(double)) == 0);
  CHECK(std::memcmp(&a.coordination.mean, &b.coordination.mean, sizeof(double)) == 0);
  CHECK(std::memcmp(&a.coordination.mean_no_rattlers, &b.coordination.mean_no_rattlers,
                    sizeof(double)) == 0);
  CHECK(std::memcmp(&a.coordination.rattler_fraction, &b.coordination.rattler_fraction,
                    sizeof(double)) == 0);
  CHECK(a.has_angle == b.has_angle);
  CHECK(std::memcmp(&a.angle_of_repose, &b.angle_of_repose, sizeof(double)) == 0);
  CHECK(a.probe_z1 == b.probe_z1);
}

}  // namespace

TEST_CASE("a packing read from a dump measures the same as in memory") {
  const std::string dir = test::scratch("measure");
  const std::string exp_path = test::write_json(dir + "/small_pile.json", small_pile());
  const ensemble::Experiment e = ensemble::read_experiment(exp_path);
  core::Particles p = known_packing(e);
  std::int64_t first_id = 1;
  const std::size_t frozen = ensemble::initial_particles(e, first_id).size();
  core::Simulation mem(e.model, p);
  const auto a = ensemble::measure_packing(e, mem);

  // the packing is what it was built to be: a cone with one rattler
  CHECK(a.frozen == frozen);
  CHECK(a.mobile == p.size() - frozen);
  CHECK(a.coordination.mean > 3);
  CHECK(a.coordination.rattler_fraction > 0);
  CHECK(a.coordination.mean_no_rattlers > a.coordination.mean);
  // the cone's columns fall by one layer per 0.98 d_p in r, but binning and the highest-top
  // rule make the fitted slope rough: only its size is checked
  CHECK(a.angle_of_repose > 25);
  CHECK(a.angle_of_repose < 60);
  CHECK(a.solid_fraction > 0.3);

  const std::string dump = dir + "/packing.dump";
  interop::write_dump_file(dump, p, e.model.box, 1234);
  std::int64_t step = 0;
  core::Simulation back = interop::simulation_from_dump(e, dump, {2}, &step);
  CHECK(step == 1234);
  const auto b = ensemble::measure_packing(e, back);
  check_same(a, b);
  CHECK(ensemble::format_packing(e, a) == ensemble::format_packing(e, b));

  SUBCASE("without the frozen type the base counts as grains") {
    core::Simulation all_mobile = interop::simulation_from_dump(e, dump, {7});
    const auto c = ensemble::measure_packing(e, all_mobile);
    CHECK(c.frozen == 0);
    CHECK(c.mobile == p.size());
  }

  SUBCASE("the forceline measure verb prints the same lines") {
    if (!std::filesystem::exists(test::forceline_binary())) {
      MESSAGE("skipped: " << test::forceline_binary() << " not built");
      return;
    }
    const std::string log = dir + "/measure.log";
    const int rc = test::wait_exit(
        test::spawn({"measure", dump, "--experiment", exp_path, "--frozen-types", "2"}, log));
    const std::string out = test::read_text(log);
    INFO(out);
    CHECK(rc == 0);
    CHECK(out.find(ensemble::format_packing(e, a)) != std::string::npos);
    CHECK(out.find("N retained " + std::to_string(a.mobile) + " (frozen " + std::to_string(frozen) +
                   ")") != std::string::npos);
    CHECK(out.find("(dump step 1234)") != std::string::npos);
  }

  SUBCASE("a forceline state file measures as its dump does") {
    if (!std::filesystem::exists(test::forceline_binary())) {
      MESSAGE("skipped: " << test::forceline_binary() << " not built");
      return;
    }
    mem.evaluate_contacts();
    ensemble::ParticleState st = ensemble::capture_state(mem, false);
    st.provenance.experiment = e.source;
    st.step = 1234;
    st.is_static = true;
    st.record.steps = 1234;
    const std::string state = dir + "/state.h5";
    ensemble::write_state(state, st);
    const std::string log = dir + "/measure_state.log";
    const int rc = test::wait_exit(test::spawn({"measure", state, "--experiment", exp_path}, log));
    const std::string out = test::read_text(log);
    INFO(out);
    CHECK(rc == 0);
    // the state keeps the frozen flags itself (no --frozen-types) and every double exactly
    CHECK(out.find(ensemble::format_packing(e, a)) != std::string::npos);
    CHECK(out.find("(state step 1234)") != std::string::npos);
    CHECK(out.find("forceline state: static") != std::string::npos);
  }
}

// The probe's band: 2 d_p margins on a pile at least 7 d_p high at the axis, 1 d_p on a lower
// one, and no number (NaN, said so) where the band would be under 1.5 d_p. The cone's axis
// column has its top at 0.48 + (L - 1) 0.98 + 0.5 for L layers: 7.84 (L = 8), 4.90 (L = 5),
// 2.94 (L = 3), the lowest surface point inside 0.3 R (the three-bin mean there) a little
// lower.
TEST_CASE("the packing-fraction probe keeps its band inside the pile or is not measured") {
  const std::string dir = test::scratch("measure_probe");
  const ensemble::Experiment e =
      ensemble::read_experiment(test::write_json(dir + "/small_pile.json", small_pile()));
  const double base = e.base->top;
  auto measure = [&](double apex_layers) {
    core::Simulation sim(e.model, known_packing(e, apex_layers));
    return ensemble::measure_packing(e, sim);
  };
  const auto tall = measure(8), low = measure(5), flat = measure(3);
  CHECK(tall.probe_z0 == doctest::Approx(base + 2));
  CHECK(low.probe_z0 == doctest::Approx(base + 1));
  // a simple cubic lattice of spacing 0.98: pi/6 / 0.98^3 = 0.556 in the bulk; the probe's
  // r < 1.5 holds 9 columns (area 9 x 0.98^2 against pi 1.5^2: 22 % more grain), so only the
  // range is checked, the same for both bands
  for (const auto* r : {&tall, &low}) {
    CHECK(std::isfinite(r->solid_fraction));
    CHECK(r->solid_fraction > 0.5);
    CHECK(r->solid_fraction < 0.75);
  }
  CHECK(flat.probe_z1 - flat.probe_z0 < 1.5);
  CHECK(std::isnan(flat.solid_fraction));
  CHECK(ensemble::format_packing(e, flat).find("solid fraction not measured") != std::string::npos);
}

// The 3-D silo of rectangular section is periodic along y: its probe is the slab
// |x - axis_x| < 0.3 R over the whole period, not a cylinder about (axis_x, axis_y), which
// for y in [0, L) lies half outside the period and read about half the true fraction (0.32
// for a bumpy silo's static state). A simple lattice whose sites are
// counted here independently: the measured fraction is their volume over the slab's.
TEST_CASE("a 3-D silo periodic in y is probed in a slab over the whole period") {
  const ensemble::Experiment e = ensemble::read_experiment(std::string(FORCELINE_SOURCE_DIR) +
                                                           "/examples/08_3d_silo_bumpy_quick.json");
  REQUIRE(e.model.box.periodic[1]);
  const double Ly = e.model.box.length(1), base = e.base->top;
  const int ny = 12;
  const double sy = Ly / ny, r = 0.5;
  core::Particles p;
  std::int64_t id = 1;
  for (int ix = -5; ix < 5; ++ix)  // columns at x = -4.5 ... 4.5: R = 4.5, slab |x| < 1.35
    for (int iy = 0; iy < ny; ++iy)
      for (int iz = 0; iz < 20; ++iz)
        p.add(id++, ix + 0.5, e.model.box.lo[1] + (iy + 0.25) * sy, base + 0.5 + iz, r,
              8 * r * r * r, 1, 0);
  core::Simulation sim(e.model, p);
  const auto m = ensemble::measure_packing(e, sim);
  CHECK(m.probe_slab == Ly);
  REQUIRE(m.probe_radius == doctest::Approx(1.35));
  int inside = 0;  // sites in the slab and the band: the columns x = +-0.5
  for (std::size_t i = 0; i < p.size(); ++i)
    inside += std::fabs(p.x[i]) < m.probe_radius && p.z[i] >= m.probe_z0 && p.z[i] <= m.probe_z1;
  const double expect = inside * (4.0 / 3.0 * M_PI * r * r * r) /
                        (2 * m.probe_radius * Ly * (m.probe_z1 - m.probe_z0));
  CHECK(inside == 2 * ny * 16);  // 20 layers less two at each margin (z0 = base + 2)
  CHECK(m.solid_fraction == doctest::Approx(expect).epsilon(1e-12));
  // 2 columns in a slab 2.7 wide of a lattice 1 x 1.04 x 1: (2 / 2.7) pi/6 / 1.04 = 0.372
  CHECK(m.solid_fraction == doctest::Approx(2 / 2.7 * M_PI / 6 / sy).epsilon(1e-3));
}
