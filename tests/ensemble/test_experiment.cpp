// Experiment files: every shipped example loads; malformed files are rejected with the file
// and the key path; a tiny experiment runs to its static state.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>

#include "ensemble/checkpoint_file.hpp"
#include "ensemble/experiment.hpp"
#include "ensemble/realisation_runner.hpp"
#include "ensemble/state_file.hpp"
#include "ensemble_support.hpp"

using namespace forceline;
using nlohmann::json;

namespace {

json tiny_pile() {
  // a 2-D pile of ~100 grains on a raised bumpy row of half-width 8
  return json::parse(R"({
    "name": "tiny", "geometry": "pile", "dimension": 2, "seed": 3,
    "box": {"lo": [-10, -1, -2], "hi": [10, 1, 30]},
    "bumpy_base": {"top": 0, "x": [-8, 8]},
    "deposition": {"region": {"shape": "cuboid", "x": [-2.5, 2.5], "z": [8, 18]},
                   "solid_fraction": 0.2, "diameter": [0.8, 1.2], "count": 100},
    "deletion": {"radius": 8, "z_below": -1},
    "stop": {"max_time": 200}
  })");
}

// The tiny pile without its deletion rule: what rolls off the row (|x| > 8) falls out
// through the box's floor face at z = -2 and is removed there.
ensemble::Experiment pile_without_deletion() {
  json j = tiny_pile();
  j.erase("deletion");
  return ensemble::read_experiment(j, "tiny.json");
}

std::string error_of(const json& j) {
  try {
    ensemble::read_experiment(j, "exp.json");
  } catch (const io::ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("every shipped example experiment loads") {
  int n = 0;
  for (const char* sub : {"/examples", "/examples/lammps"})
    for (const auto& f :
         std::filesystem::directory_iterator(std::string(FORCELINE_SOURCE_DIR) + sub)) {
      const auto name = f.path().filename().string();
      if (f.path().extension() != ".json" || name.find("advance") != std::string::npos) continue;
      CAPTURE(name);
      CHECK_NOTHROW(ensemble::read_experiment(f.path().string()));
      ++n;
    }
  CHECK(n >= 19);  // 18 in examples/, slot_silo and the two R = 10 piles in examples/lammps/
}

TEST_CASE("a geometry reads as the enum it names and prints as the JSON spells it") {
  for (const auto& name : ensemble::geometry_names()) {
    CAPTURE(name);
    const auto g = ensemble::parse_geometry(name);
    REQUIRE(g);
    CHECK(ensemble::to_string(*g) == name);
    json j = tiny_pile();
    j["geometry"] = name;
    CHECK(ensemble::read_experiment(j, "pile.json").geometry == *g);
  }
  CHECK(ensemble::geometry_names() ==
        std::vector<std::string>{"pile", "silo", "cylindrical_silo", "bed"});
  CHECK_FALSE(ensemble::parse_geometry("tower"));
  json j = tiny_pile();
  j.erase("geometry");  // the default
  CHECK(ensemble::read_experiment(j, "pile.json").geometry == ensemble::Geometry::bed);
}

TEST_CASE("malformed experiments are rejected with file and key path") {
  struct Case {
    const char* what;
    std::function<void(json&)> edit;
    const char* expect;
  };
  const Case cases[] = {
      {"unknown top-level key", [](json& j) { j["seeed"] = 1; }, "exp.json: /seeed: unknown key"},
      {"unknown nested key", [](json& j) { j["deposition"]["cont"] = 5; },
       "/deposition/cont: unknown key"},
      {"wrong type", [](json& j) { j["seed"] = "one"; }, "/seed: expected an integer, got string"},
      {"negative seed", [](json& j) { j["seed"] = -4; }, "/seed: must be >= 0"},
      {"dimension 4", [](json& j) { j["dimension"] = 4; }, "/dimension: must be 2 or 3"},
      {"unknown geometry", [](json& j) { j["geometry"] = "tower"; },
       "exp.json: /geometry: 'tower' is not one of: pile, silo, cylindrical_silo, bed"},
      {"negative diameter",
       [](json& j) {
         j["deposition"]["diameter"] = {-0.8, 1.2};
       },
       "/deposition/diameter: expected [dmin, dmax]"},
      {"inverted diameters",
       [](json& j) {
         j["deposition"]["diameter"] = {1.2, 0.8};
       },
       "/deposition/diameter"},
      {"zero count", [](json& j) { j["deposition"]["count"] = 0; },
       "/deposition/count: must be >= 1"},
      {"NaN-like string fraction", [](json& j) { j["deposition"]["solid_fraction"] = "nan"; },
       "/deposition/solid_fraction: expected a number"},
      {"zero fraction", [](json& j) { j["deposition"]["solid_fraction"] = 0; },
       "/deposition/solid_fraction: must be > 0"},
      {"impossible fraction", [](json& j) { j["deposition"]["solid_fraction"] = 0.9; },
       "/deposition/solid_fraction: random placement cannot exceed"},
      {"region outside the box",
       [](json& j) {
         j["deposition"]["region"]["z"] = {25, 40};
       },
       "/deposition/region: the deposition region is not inside the box"},
      {"empty region",
       [](json& j) {
         j["deposition"]["region"]["x"] = {2, -2};
       },
       "/deposition/region/x: expected [lo, hi] with hi > lo"},
      {"unknown shape", [](json& j) { j["deposition"]["region"]["shape"] = "sphere"; },
       "/deposition/region/shape: 'sphere' is not one of"},
      {"2-D cylinder region",
       [](json& j) {
         j["deposition"]["region"] = {{"shape", "cylinder"}, {"radius", 3}, {"z", {8, 18}}};
       },
       "a 2-D experiment deposits from a thin cuboid"},
      {"time step too large", [](json& j) { j["dt"] = 2e-3; },
       "/dt: time step 0.002 resolves the contact time"},
      {"negative time step", [](json& j) { j["dt"] = -1e-4; }, "/dt: must be > 0"},
      {"negative deletion radius", [](json& j) { j["deletion"]["radius"] = -8; },
       "/deletion/radius: must be > 0"},
      {"missing deposition", [](json& j) { j.erase("deposition"); },
       "/deposition: required key is missing"},
      {"missing box", [](json& j) { j.erase("box"); }, "/box: required key is missing"},
      {"2-D box without the plane",
       [](json& j) {
         j["box"]["lo"] = {-10, 0.5, -2};
         j["box"]["hi"] = {10, 2, 30};
       },
       "/box: a 2-D experiment's box must contain the plane y = 0"},
      {"overlapping walls",
       [](json& j) {
         j["walls"] =
             json::parse(R"([{"axis": "x", "position": 5}, {"axis": "x", "position": 5.5}])");
       },
       "/walls/1: overlaps wall 0"},
      {"wall outside the box",
       [](json& j) { j["walls"] = json::parse(R"([{"axis": "x", "position": 50}])"); },
       "/walls/0/position: plane wall outside the box"},
      {"base below the box", [](json& j) { j["bumpy_base"]["top"] = -1.5; },
       "/bumpy_base/top: the base's spheres reach below the box"},
      {"side wall side 0",
       [](json& j) {
         j["bumpy_side_walls"] = json::parse(R"([{"inner": 8, "side": 0, "z": [0, 20]}])");
       },
       "/bumpy_side_walls/0/side: must be +1"},
      {"lift of a missing wall",
       [](json& j) { j["stages"] = json::parse(R"([{"lift": {"wall": "tube"}}])"); },
       "/stages/0/lift/wall: no cylinder wall named 'tube'"},
      {"level-off window zero",
       [](json& j) {
         j["deposition"]["level_off"] = {{"window", 0}};
       },
       "/deposition/level_off/window: must be > 0"},
      {"check interval below dt", [](json& j) { j["stop"]["check_interval"] = 1e-6; },
       "/stop/check_interval: must be at least one time step"},
      {"periodic y in 2-D",
       [](json& j) {
         j["box"]["periodic"] = {false, true, false};
       },
       "/box: a 2-D experiment cannot be periodic in y"},
      {"friction negative",
       [](json& j) {
         j["contact"] = {{"mu", -1}};
       },
       "/contact/mu: must be >= 0"},
      // JSON text cannot hold NaN or infinity (1e999 is a syntax error to nlohmann::json),
      // but a caller may hand over any json value
      {"infinite time step", [](json& j) { j["dt"] = std::numeric_limits<double>::infinity(); },
       "/dt: must be finite"},
      {"NaN solid fraction", [](json& j) { j["deposition"]["solid_fraction"] = std::nan(""); },
       "/deposition/solid_fraction: must be finite"},
      {"not an object",
       [](json& j) {
         j = json::array({1, 2});
       },
       "exp.json: /: expected an object, got array"},
      {"gravity of two components",
       [](json& j) {
         j["gravity"] = {0, -1};
       },
       "/gravity: expected 3 numbers, got 2"},
      {"zero threads", [](json& j) { j["threads"] = 0; }, "/threads: must be >= 1"},
      {"zero overlap guard", [](json& j) { j["max_overlap"] = 0; }, "/max_overlap: must be > 0"},
      {"box of zero width", [](json& j) { j["box"]["hi"][0] = -10; },
       "/box/hi: hi must exceed lo on every axis (axis x)"},
      {"periodic flag not a boolean",
       [](json& j) {
         j["box"]["periodic"] = {1, false, false};
       },
       "/box/periodic/0: expected true or false"},
      {"cylinder upside down",
       [](json& j) {
         j["walls"] = json::parse(R"([{"type": "cylinder", "radius": 5, "zlo": 3, "zhi": 1}])");
       },
       "/walls/0/zhi: must exceed zlo"},
      {"zero smallest diameter",
       [](json& j) {
         j["deposition"]["diameter"] = {0, 1};
       },
       "/deposition/diameter: expected [dmin, dmax] with 0 < dmin <= dmax"},
      {"fractional count", [](json& j) { j["deposition"]["count"] = 10.5; },
       "/deposition/count: expected an integer, got number"},
      {"negative level-off growth",
       [](json& j) {
         j["deposition"]["level_off"] = {{"window", 1}, {"growth", -0.1}};
       },
       "/deposition/level_off/growth: must be > 0"},
      {"negative time limit", [](json& j) { j["stop"]["max_time"] = -5; },
       "/stop/max_time: must be > 0"},
      {"snapshots both ways",
       [](json& j) {
         j["snapshots"] = {{"every", 1}, {"times", {1, 2}}};
       },
       "/snapshots: give either 'every' or 'times'"},
      {"snapshot times decreasing",
       [](json& j) {
         j["snapshots"] = {{"times", {2, 1}}};
       },
       "/snapshots/times: times must be >= 0 and increasing"},
      {"lift of a plane wall",
       [](json& j) {
         j["walls"] = json::parse(R"([{"name": "gate", "axis": "x", "position": 5}])");
         j["stages"] = json::parse(R"([{"lift": {"wall": "gate"}}])");
       },
       "/stages/0/lift/wall: no cylinder wall named 'gate'"},
  };
  for (const auto& c : cases) {
    json j = tiny_pile();
    c.edit(j);
    const std::string m = error_of(j);
    CHECK_MESSAGE(m.find(c.expect) != std::string::npos, c.what << ": got '" << m << "'");
  }
  CHECK(sizeof(cases) / sizeof(cases[0]) >= 45);
}

TEST_CASE("a JSON syntax error names the file, line and column") {
  const auto path = std::filesystem::temp_directory_path() / "forceline_bad.json";
  {
    std::ofstream o(path);
    o << "{\n  \"name\": \"x\",\n  \"seed\": 1,,\n}\n";
  }
  try {
    ensemble::read_experiment(path.string());
    FAIL("no error");
  } catch (const io::ConfigError& e) {
    const std::string m = e.what();
    CHECK(m.find(path.string() + ":3:") != std::string::npos);
  }
  std::filesystem::remove(path);
}

TEST_CASE("a tiny 2-D pile reaches the static state, deleting what falls off the rim") {
  const auto e = ensemble::read_experiment(tiny_pile(), "tiny.json");
  ensemble::RealisationRunner run(e, 0);
  const auto r = run.run();
  MESSAGE(r.message << "; retained " << r.retained << " of " << r.inserted << " at t = " << r.time);
  CHECK(r.is_static);
  CHECK(r.inserted == 100);
  CHECK(r.retained + r.removed == r.inserted);
  const auto& p = run.simulation().particles();
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.flags[i] & core::kFrozen) continue;
    CHECK(std::fabs(p.x[i]) <= 8.0);  // nothing beyond the rim survives
    CHECK(p.release_time[i] >= 0.0);  // every grain left the region at a known time
    CHECK(p.y[i] == 0.0);
  }
  // the stop fired only after a whole window below the threshold
  CHECK(run.simulation().kinetic_energy() / static_cast<double>(r.retained) < 1e-10);
}

TEST_CASE("grains that fall below the box are removed and named, so the pile still stops") {
  // what rolls off the row falls past the base and nothing below brings it back; kept, it
  // would fall for ever and hold the energy above the threshold to max_time
  const auto e = pile_without_deletion();
  ensemble::RealisationRunner run(e, 0);
  const auto r = run.run();
  MESSAGE(r.message << "; retained " << r.retained << " of " << r.inserted << " at t = " << r.time);
  CHECK(r.is_static);
  CHECK(r.time < e.max_time);
  CHECK(r.inserted == 100);
  REQUIRE(r.removed > 0);  // the deleting run of the same pile removes grains off the rim
  CHECK(r.retained + r.removed == r.inserted);
  CHECK(r.message.find("; " + std::to_string(r.removed) + " grains fell below the box") !=
        std::string::npos);
  const auto& p = run.simulation().particles();
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!(p.flags[i] & core::kFrozen)) CHECK(p.z[i] >= -2.0);
}

TEST_CASE("a checkpoint taken after grains fell below the box continues bitwise, the count kept") {
  // the pile of the test above, stopped at the first check point after a grain has fallen,
  // written to HDF5, read back and continued: the same static state bit for bit, and the
  // fallen and removed counts (and the message that names them) carried across the file
  const auto e = pile_without_deletion();
  ensemble::RealisationRunner a(e, 0);
  const auto ra = a.run();
  REQUIRE(ra.is_static);
  REQUIRE(ra.removed > 1);
  const std::string path = test::scratch("fallen_checkpoint") + "/checkpoint.h5";
  ensemble::RealisationRunner b(e, 0);
  std::int64_t fallen_then = 0;
  b.run([&](const ensemble::RealisationRunner& r) {
    if (r.progress().fallen == 0) return true;
    fallen_then = r.progress().fallen;
    ensemble::Provenance p;
    p.experiment = e.source;
    p.seed = r.seed();
    ensemble::write_checkpoint(path, ensemble::make_checkpoint(r, p, 0.0));
    return false;
  });
  // more grains fall after the checkpoint than before it, so the counts must add up
  REQUIRE(fallen_then > 0);
  REQUIRE(fallen_then < ra.removed);
  ensemble::Checkpoint c = ensemble::read_checkpoint(path);
  CHECK(c.progress.fallen == fallen_then);
  CHECK(c.progress.removed == fallen_then);
  ensemble::RealisationRunner resumed = test::resume_from(e, 0, std::move(c));
  const auto rr = resumed.run();
  CHECK(rr.is_static);
  CHECK(rr.removed == ra.removed);
  CHECK(rr.retained == ra.retained);
  CHECK(rr.message == ra.message);
  CHECK(resumed.simulation().step_count() == a.simulation().step_count());
  test::check_same_particles(a.simulation().particles(), resumed.simulation().particles());
}

TEST_CASE("a pile pours until the retained count levels off, never before level_off/start") {
  // The tiny pile with a cap far above what its rim holds, so only the level-off can end
  // the pour. The first levelling window opens at `start`, so the earliest end is
  // start + window; after it, the retained count over the last window grew by < growth.
  auto j = tiny_pile();
  j["deposition"]["count"] = 5000;
  const double start = 30, window = 5;
  j["deposition"]["level_off"] = {{"window", window}, {"growth", 0.01}, {"start", start}};
  j["stop"]["max_time"] = 400;
  const auto e = ensemble::read_experiment(j, "tiny.json");
  ensemble::RealisationRunner run(e, 0);
  double done_at = -1;
  const auto r = run.run([&](const ensemble::RealisationRunner& rr) {
    if (done_at < 0 && rr.progress().pouring_done) done_at = rr.simulation().time();
    return true;
  });
  MESSAGE("pour ended at t = " << done_at << ", retained " << r.retained << " of " << r.inserted);
  CHECK(r.is_static);
  CHECK(r.inserted < 5000);                 // the cap did not end it
  CHECK(done_at >= start + window - 1e-9);  // not before the first full window after start
  CHECK(r.retained + r.removed == r.inserted);
}

TEST_CASE("a deposition region the heap has grown into ends the run as stalled, not at max_time") {
  // The tiny pile's region lowered onto the base: the first fill's grains come to rest
  // inside it, so the region never drains and no second fill comes. Every grain at rest for
  // a static window with grains still to insert is reported as a stall and stored as not
  // static, long before the time limit.
  auto j = tiny_pile();
  j["deposition"]["region"]["z"] = {0.3, 10};
  j["deposition"]["count"] = 5000;
  j["stop"]["max_time"] = 400;
  const auto e = ensemble::read_experiment(j, "tiny.json");
  ensemble::RealisationRunner run(e, 0);
  const auto r = run.run();
  MESSAGE(r.message);
  CHECK_FALSE(r.is_static);
  CHECK(r.time < 100);  // the fill settles in a few tens of time units
  CHECK(r.inserted > 0);
  CHECK(r.inserted < 5000);
  CHECK(run.depositor().fills() == 1);
  CHECK(run.depositor().region_occupied(run.simulation()));
  CHECK(r.ke_per_particle < e.static_threshold);
  CHECK(r.message.find("deposition stalled at t = ") == 0);
  CHECK(r.message.find(std::to_string(r.inserted) + " of 5000 grains inserted") !=
        std::string::npos);
}

TEST_CASE(
    "a grain spinning about its contact normal holds the total-energy stop open, not the "
    "translational one") {
  // One grain dropped onto a flat frictional floor, then set spinning about the vertical:
  // with w parallel to the contact normal the contact point does not slide (w x n = 0), and
  // the law has no twisting resistance, so the spin never decays: the mode that held 2 of 8
  // 3-D rained piles open (docs/DEPOSITION.md). The total-energy criterion (SPEC, the
  // default) must wait for it until max_time; "energy": "translational" must not.
  for (const std::string energy : {"total", "translational"}) {
    CAPTURE(energy);
    json j = json::parse(R"({
      "name": "spin", "geometry": "bed", "dimension": 3, "seed": 2,
      "box": {"lo": [-3, -3, -1], "hi": [3, 3, 6]},
      "walls": [{"type": "plane", "name": "floor", "axis": "z", "position": 0}],
      "deposition": {"region": {"shape": "cuboid", "x": [-0.5, 0.5], "y": [-0.5, 0.5],
                                "z": [0.5, 1.5]},
                     "solid_fraction": 0.01, "diameter": [1, 1], "count": 1},
      "stop": {"max_time": 60, "threshold": 1e-10, "window": 0.5}
    })");
    j["stop"]["energy"] = energy;
    const auto e = ensemble::read_experiment(j, "spin.json");
    ensemble::RealisationRunner run(e, 0);
    // pour the grain, then set it spinning at the first check point after its insertion
    run.run([](const ensemble::RealisationRunner& r) { return r.depositor().inserted() == 0; });
    auto& p = run.simulation().particles();
    REQUIRE(p.size() == 1);
    const double wz = 0.1;  // rotational energy 0.2 m R^2 wz^2 = 5e-4 per grain
    p.wz[0] = wz;
    const auto r = run.run();
    MESSAGE(r.message);
    if (energy == "total") {
      CHECK_FALSE(r.is_static);
      CHECK(r.time >= 60.0);
      CHECK(r.message.find("100 % of that rotational") != std::string::npos);
      // and says how to go on without it
      CHECK(r.message.find("--stop-energy translational") != std::string::npos);
    } else {
      CHECK(r.is_static);
      CHECK(r.time < 60.0);
      CHECK(r.message.find("translational kinetic energy") != std::string::npos);
    }
    // the spin is exactly undamped: the floor's torque on it is zero to the last bit
    CHECK(p.wz[0] == wz);
    CHECK(p.z[0] < 0.5);  // resting on the floor (overlap under its weight)
  }
}

TEST_CASE("a bumpy base and side walls over a periodic y tile the period, with no seam") {
  // Example 08's box is periodic in y with L = 12.5, not a multiple of the close-packed row
  // pitch (0.866) nor of the spheres' pitch along a wall row (1): rows that stopped where
  // the pitch ran out left a gap of 1.24 between the last base row and the first one's
  // image, through which grains of 0.8 fell (6 of 9310 per realisation). Now every gap
  // between neighbouring rows, the one across the wrap included, is the same.
  const auto e = ensemble::read_experiment(std::string(FORCELINE_SOURCE_DIR) +
                                           "/examples/08_3d_silo_bumpy_quick.json");
  REQUIRE(e.model.box.periodic[1]);
  const double L = e.model.box.length(1);
  std::int64_t id = 1;
  const core::Particles p = ensemble::initial_particles(e, id);
  const auto gaps = [&](auto select) {  // sorted distinct y of the selected spheres, wrapped
    std::vector<double> ys;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (select(i)) ys.push_back(p.y[i]);
    std::sort(ys.begin(), ys.end());
    ys.erase(std::unique(ys.begin(), ys.end(),
                         [](double a, double b) { return std::fabs(a - b) < 1e-9; }),
             ys.end());
    std::vector<double> g;
    for (std::size_t k = 0; k + 1 < ys.size(); ++k) g.push_back(ys[k + 1] - ys[k]);
    g.push_back(ys.front() + L - ys.back());
    return g;
  };
  const auto base_rows = gaps([&](std::size_t i) { return p.z[i] < e.base->top - 0.25; });
  CHECK(base_rows.size() == 14);  // an even count, so the alternate shift matches at the wrap
  for (const double g : base_rows) CHECK(g == doctest::Approx(L / 14).epsilon(1e-12));
  // one wall row (the lowest): its spheres along y
  double zlow = 1e300;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.x[i] > e.base->x1 + 0.25) zlow = std::min(zlow, p.z[i]);
  const auto wall_row = gaps(
      [&](std::size_t i) { return p.x[i] > e.base->x1 + 0.25 && std::fabs(p.z[i] - zlow) < 1e-9; });
  CHECK(wall_row.size() == 13);
  for (const double g : wall_row) CHECK(g == doctest::Approx(L / 13).epsilon(1e-12));
  // every y inside the period [lo, hi): positions are wrapped only at a rebuild
  for (std::size_t i = 0; i < p.size(); ++i) {
    CHECK(p.y[i] >= e.model.box.lo[1]);
    CHECK(p.y[i] < e.model.box.hi[1]);
  }
}
