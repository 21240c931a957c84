// Bad input through the command line: malformed experiment, closure and analysis files and
// bad options given to `forceline run`, `forceline closure` and `forceline analyse`. Every
// case must exit non-zero with a message naming the file (or option) and the key path, and
// leave no partial output: the --out folder is never created and no file appears or
// changes in the case's folder. A run whose grains blow up stops naming step, particle and
// cause, its last checkpoint kept.
#include <functional>
#include <map>

#include "ensemble/checkpoint_file.hpp"
#include "ensemble/ensemble_runner.hpp"
#include "ensemble/state_file.hpp"
#include "ensemble_support.hpp"
#include "io/hdf5_file.hpp"

using namespace forceline;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

std::string put(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
  return path;
}

// The tiny box with one edit, as text.
std::string experiment(const std::function<void(json&)>& edit) {
  json j = test::tiny_box();
  edit(j);
  return j.dump(1);
}

const char* kClosure = R"({
  "geometry": {"kind": "silo", "coordinates": "cartesian", "half_width": 10, "height": 50},
  "drift": {"preset": "bumpy_silo"},
  "diffusivity": 1.41,
  "rho_g": 1.0,
  "grid": {"lateral_cells": 20, "depth_steps": 50}
})";

// The closure file above with one edit, as text.
std::string closure(const std::function<void(json&)>& edit) {
  json j = json::parse(kClosure);
  edit(j);
  return j.dump(1);
}

// A small finished ensemble (one static realisation of the tiny box), made once.
const std::string& ensemble_folder() {
  static const std::string dir = [] {
    const std::string base = test::scratch("bad_input_ensemble_" + std::to_string(getpid()));
    const std::string exp = test::write_json(base + "/tiny_box.json", test::tiny_box());
    const int rc =
        test::run_forceline({"run", exp, "--out", base + "/ens", "--log"}, base + "/run.log");
    INFO(test::read_text(base + "/run.log"));
    REQUIRE(rc == 0);
    return base + "/ens";
  }();
  return dir;
}

// A copy of the finished ensemble in `dir`/ens; returns its path.
std::string copy_ensemble(const std::string& dir) {
  const std::string ens = dir + "/ens";
  fs::copy(ensemble_folder(), ens, fs::copy_options::recursive);
  return ens;
}

std::string state0(const std::string& ens) {
  return ens + "/realisation_00000/state.h5";
}

// One bad input: `args` (after "forceline") built in the case folder `dir`; every fragment
// of `expect` must be in the message ("{dir}" stands for the folder).
struct BadInput {
  const char* kind;  // experiment, closure, analysis
  const char* what;
  std::function<std::vector<std::string>(const std::string& dir)> args;
  std::vector<std::string> expect;
};

std::vector<std::string> run_bad(const std::string& dir, const std::string& text) {
  return {"run", put(dir + "/bad.json", text), "--out", dir + "/out", "--log"};
}
std::vector<std::string> closure_bad(const std::string& dir, const std::string& text) {
  return {"closure", put(dir + "/bad.json", text), "--out", dir + "/out"};
}
std::vector<std::string> run_good(const std::string& dir, std::vector<std::string> options) {
  std::vector<std::string> a = {"run", test::write_json(dir + "/good.json", test::tiny_box()),
                                "--out", dir + "/out", "--log"};
  a.insert(a.end(), options.begin(), options.end());
  return a;
}
std::vector<std::string> analyse(const std::string& ens, std::vector<std::string> options) {
  std::vector<std::string> a = {"analyse", ens};
  a.insert(a.end(), options.begin(), options.end());
  return a;
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (auto at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size()))
    s.replace(at, from.size(), to);
  return s;
}

// A text edit that JSON values cannot express (NaN, 1e999): the text must hold `from`.
std::string edit_text(const std::string& s, const std::string& from, const std::string& to) {
  REQUIRE(contains(s, from));
  return replace_all(s, from, to);
}

}  // namespace

TEST_CASE("bad experiment, closure and analysis files and options through the command line") {
  const std::string tiny = experiment([](json&) {});
  const BadInput cases[] = {
      // ---- experiments: forceline run BAD.json --out D
      {"experiment",
       "a syntax error",
       [](const std::string& d) { return run_bad(d, "{\n \"name\": \"x\",,\n}\n"); },
       {"{dir}/bad.json:2:", "JSON syntax error"}},
      {"experiment",
       "NaN is not JSON",
       [&](const std::string& d) {
         return run_bad(d, edit_text(tiny, "\"dt\": 0.0004", "\"dt\": NaN"));
       },
       {"{dir}/bad.json:", "JSON syntax error"}},
      {"experiment",
       "a file cut short",
       [&](const std::string& d) { return run_bad(d, tiny.substr(0, tiny.size() / 2)); },
       {"{dir}/bad.json:", "JSON syntax error"}},
      {"experiment",
       "an empty file",
       [](const std::string& d) { return run_bad(d, ""); },
       {"{dir}/bad.json:1:1: JSON syntax error"}},
      {"experiment",
       "nesting 20000 levels deep (a stack overflow when copied)",
       [](const std::string& d) {
         return run_bad(d, std::string(20000, '[') + std::string(20000, ']'));
       },
       {"{dir}/bad.json: JSON nested deeper than 64 levels"}},
      {"experiment",
       "an array, not an object",
       [](const std::string& d) { return run_bad(d, "[1, 2]"); },
       {"{dir}/bad.json: /: expected an object, got array"}},
      {"experiment",
       "a missing file",
       [](const std::string& d) {
         return std::vector<std::string>{"run", d + "/missing.json", "--out", d + "/out"};
       },
       {"{dir}/missing.json: cannot open file"}},
      {"experiment",
       "a folder, not a file",
       [](const std::string& d) {
         fs::create_directories(d + "/folder.json");
         return std::vector<std::string>{"run", d + "/folder.json", "--out", d + "/out"};
       },
       {"{dir}/folder.json: is a folder, not a JSON file"}},
      {"experiment",
       "an unknown key",
       [](const std::string& d) { return run_bad(d, experiment([](json& j) { j["seeed"] = 1; })); },
       {"{dir}/bad.json: /seeed: unknown key (misspelt?)"}},
      {"experiment",
       "an unknown nested key",
       [](const std::string& d) {
         return run_bad(d, experiment([](json& j) { j["contact"]["kn_typo"] = 1; }));
       },
       {"{dir}/bad.json: /contact/kn_typo: unknown key"}},
      {"experiment",
       "a number as a string",
       [](const std::string& d) {
         return run_bad(d, experiment([](json& j) { j["dt"] = "4e-4"; }));
       },
       {"{dir}/bad.json: /dt: expected a number, got string"}},
      {"experiment",
       "a number too large for a double",
       [&](const std::string& d) {
         return run_bad(d, edit_text(tiny, "\"kn\": 20000.0", "\"kn\": 1e999"));
       },
       {"{dir}/bad.json: not valid JSON", "number overflow parsing '1e999'"}},
      {"experiment",
       "a negative stiffness",
       [](const std::string& d) {
         return run_bad(d, experiment([](json& j) { j["contact"]["kn"] = -2e4; }));
       },
       {"{dir}/bad.json: /contact/kn: must be > 0"}},
      {"experiment",
       "a zero time step",
       [](const std::string& d) { return run_bad(d, experiment([](json& j) { j["dt"] = 0; })); },
       {"{dir}/bad.json: /dt: must be > 0"}},
      {"experiment",
       "a time step too large for the stiffness",
       [](const std::string& d) { return run_bad(d, experiment([](json& j) { j["dt"] = 0.01; })); },
       {"{dir}/bad.json: /dt: time step 0.01 resolves the contact time"}},
      {"experiment",
       "negative grain sizes",
       [](const std::string& d) {
         return run_bad(d, experiment([](json& j) { j["deposition"]["diameter"] = {-1, 1}; }));
       },
       {"{dir}/bad.json: /deposition/diameter: expected [dmin, dmax] with 0 < dmin"}},
      {"experiment",
       "a box of zero height",
       [](const std::string& d) {
         return run_bad(d, experiment([](json& j) { j["box"]["hi"][2] = -1; }));
       },
       {"{dir}/bad.json: /box/hi: hi must exceed lo on every axis (axis z)"}},
      {"experiment",
       "a deposition region outside the box",
       [](const std::string& d) {
         return run_bad(d, experiment([](json& j) { j["deposition"]["region"]["z"] = {15, 25}; }));
       },
       {"{dir}/bad.json: /deposition/region: the deposition region is not inside the box"}},
      {"experiment",
       "two walls in one place",
       [](const std::string& d) {
         return run_bad(d, experiment([](json& j) { j["walls"][2]["position"] = -4.2; }));
       },
       {"{dir}/bad.json: /walls/2: overlaps wall 1"}},
      {"experiment",
       "a wall outside the box",
       [](const std::string& d) {
         return run_bad(d, experiment([](json& j) { j["walls"][0]["position"] = -3; }));
       },
       {"{dir}/bad.json: /walls/0/position: plane wall outside the box"}},
      {"experiment",
       "zero grains",
       [](const std::string& d) {
         return run_bad(d, experiment([](json& j) { j["deposition"]["count"] = 0; }));
       },
       {"{dir}/bad.json: /deposition/count: must be >= 1"}},
      {"experiment",
       "a negative overlap guard",
       [](const std::string& d) {
         return run_bad(d, experiment([](json& j) { j["max_overlap"] = -0.1; }));
       },
       {"{dir}/bad.json: /max_overlap: must be > 0"}},
      {"experiment",
       "--realisations 0",
       [](const std::string& d) {
         return run_good(d, {"--realisations", "0"});
       },
       {"--realisations must be >= 1"}},
      {"experiment",
       "--threads 1.5",
       [](const std::string& d) {
         return run_good(d, {"--threads", "1.5"});
       },
       {"--threads: expected an integer, got '1.5'"}},
      {"experiment",
       "--checkpoint-every soon",
       [](const std::string& d) {
         return run_good(d, {"--checkpoint-every", "soon"});
       },
       {"--checkpoint-every: expected a number, got 'soon'"}},
      {"experiment",
       "--shard 3/2",
       [](const std::string& d) {
         return run_good(d, {"--shard", "3/2"});
       },
       {"shard 3/2: expected K/N with 1 <= K <= N"}},
      {"experiment",
       "an unknown option",
       [](const std::string& d) {
         return run_good(d, {"--realisation", "2"});
       },
       {"unknown option '--realisation'"}},
      {"experiment",
       "a second experiment file",
       [](const std::string& d) { return run_good(d, {"other.json"}); },
       {"more than one EXPERIMENT.json given ('{dir}/good.json' and 'other.json')"}},

      // ---- closure files: forceline closure BAD.json --out D
      {"closure",
       "a syntax error",
       [](const std::string& d) { return closure_bad(d, "{\"geometry\": {,}}"); },
       {"bad.json:1:15: JSON syntax error", "line 1"}},
      {"closure",
       "NaN is not JSON",
       [](const std::string& d) {
         return closure_bad(d, edit_text(kClosure, "\"rho_g\": 1.0", "\"rho_g\": NaN"));
       },
       {"bad.json:5:12: JSON syntax error"}},
      {"closure",
       "nesting 20000 levels deep",
       [](const std::string& d) {
         return closure_bad(d, std::string(20000, '[') + std::string(20000, ']'));
       },
       {"bad.json: JSON nested deeper than 64 levels"}},
      {"closure",
       "a number too large for a double",
       [](const std::string& d) {
         return closure_bad(d, edit_text(kClosure, "\"rho_g\": 1.0", "\"rho_g\": 1e999"));
       },
       {"bad.json: not valid JSON", "number overflow"}},
      {"closure",
       "a missing file",
       [](const std::string& d) {
         return std::vector<std::string>{"closure", d + "/missing.json", "--out", d + "/out"};
       },
       {"{dir}/missing.json: cannot open"}},
      {"closure",
       "an unknown key",
       [](const std::string& d) { return closure_bad(d, closure([](json& j) { j["rho"] = 1; })); },
       {"bad.json: /rho: unknown key"}},
      {"closure",
       "an unknown nested key",
       [](const std::string& d) {
         return closure_bad(d, closure([](json& j) { j["grid"]["cells"] = 10; }));
       },
       {"bad.json: /grid/cells: unknown key"}},
      {"closure",
       "a string for a number",
       [](const std::string& d) {
         return closure_bad(d, closure([](json& j) { j["rho_g"] = "heavy"; }));
       },
       {"bad.json: /rho_g: expected a number"}},
      {"closure",
       "a negative half width",
       [](const std::string& d) {
         return closure_bad(d, closure([](json& j) { j["geometry"]["half_width"] = -10; }));
       },
       {"bad.json: /geometry/half_width: out of range"}},
      {"closure",
       "a zero height",
       [](const std::string& d) {
         return closure_bad(d, closure([](json& j) { j["geometry"]["height"] = 0; }));
       },
       {"bad.json: /geometry/height: out of range"}},
      {"closure",
       "a pile steeper than 90 degrees",
       [](const std::string& d) {
         return closure_bad(
             d, closure([](json& j) {
               j["geometry"] = {{"kind", "pile"}, {"radius", 90}, {"angle_of_repose_deg", 95}};
               j["drift"] = 0.1;
             }));
       },
       {"bad.json: /geometry/angle_of_repose_deg: out of range"}},
      {"closure",
       "a negative diffusivity",
       [](const std::string& d) {
         return closure_bad(d, closure([](json& j) { j["diffusivity"] = -1.41; }));
       },
       {"bad.json: /diffusivity: must be >= 0"}},
      {"closure",
       "a diffusivity negative somewhere (an expression)",
       [](const std::string& d) {
         return closure_bad(d, closure([](json& j) {
                              j["diffusivity"] = {{"expression", "1.41 - x"}};
                            }));
       },
       {"{dir}/bad.json: /diffusivity: must be finite and >= 0"}},
      {"closure",
       "an unknown drift preset",
       [](const std::string& d) {
         return closure_bad(d, closure([](json& j) { j["drift"] = {{"preset", "tower"}}; }));
       },
       {"bad.json: /drift/preset"}},
      {"closure",
       "an expression with an unknown name",
       [](const std::string& d) {
         return closure_bad(d, closure([](json& j) { j["drift"] = {{"expression", "0.1*q"}}; }));
       },
       {"bad.json: /drift/expression", "unknown name 'q'"}},
      {"closure",
       "a table of mismatched lengths",
       [](const std::string& d) {
         return closure_bad(d, closure([](json& j) {
                              j["drift"] = {{"table", {{"x", {0, 1}}, {"values", {0, 1, 2}}}}};
                            }));
       },
       {"bad.json: /drift/table"}},
      {"closure",
       "no drift",
       [](const std::string& d) {
         return closure_bad(d, closure([](json& j) { j.erase("drift"); }));
       },
       {"bad.json: /drift: missing"}},
      {"closure",
       "two lateral cells",
       [](const std::string& d) {
         return closure_bad(d, closure([](json& j) { j["grid"]["lateral_cells"] = 2; }));
       },
       {"bad.json: /grid/lateral_cells: out of range"}},
      {"closure",
       "a grid too large to store",
       [](const std::string& d) {
         return closure_bad(d, closure([](json& j) {
                              j["grid"] = {{"lateral_cells", 1 << 20}, {"depth_steps", 1 << 20}};
                            }));
       },
       {"bad.json: /grid/store_every", "raise store_every"}},
      {"closure",
       "--compare with a missing file",
       [](const std::string& d) {
         return std::vector<std::string>{"closure",   put(d + "/good.json", kClosure),
                                         "--out",     d + "/out",
                                         "--compare", d + "/dem.csv"};
       },
       {"{dir}/dem.csv: cannot open"}},
      {"closure",
       "--compare with a malformed CSV",
       [](const std::string& d) {
         put(d + "/dem.csv", "quantity,coordinate,value,stderr\nbase_sigma_zz,1,heavy,\n");
         return std::vector<std::string>{"closure",   put(d + "/good.json", kClosure),
                                         "--out",     d + "/out",
                                         "--compare", d + "/dem.csv"};
       },
       {"{dir}/dem.csv: line 2: 'heavy' is not a number"}},
      {"closure",
       "--compare with a file that is not HDF5",
       [](const std::string& d) {
         put(d + "/analysis.h5", "not hdf5");
         return std::vector<std::string>{"closure",   put(d + "/good.json", kClosure),
                                         "--out",     d + "/out",
                                         "--compare", d + "/analysis.h5"};
       },
       {"{dir}/analysis.h5: cannot open as HDF5"}},

      // ---- analysis: forceline analyse DIR over damaged ensembles and with bad options
      {"analysis",
       "no folder given",
       [](const std::string&) { return std::vector<std::string>{"analyse"}; },
       {"missing DIR"}},
      {"analysis",
       "a folder that is not an ensemble",
       [](const std::string& d) { return analyse(d, {}); },
       {"{dir}/experiment.json: not found"}},
      {"analysis",
       "a malformed experiment.json in the ensemble",
       [](const std::string& d) {
         const std::string ens = copy_ensemble(d);
         put(ens + "/experiment.json", experiment([](json& j) { j["bogus"] = true; }));
         return analyse(ens, {});
       },
       {"{dir}/ens/experiment.json: /bogus: unknown key"}},
      {"analysis",
       "no state files",
       [](const std::string& d) {
         const std::string ens = copy_ensemble(d);
         fs::remove(state0(ens));
         return analyse(ens, {});
       },
       {"{dir}/ens: no realisation_*/state.h5"}},
      {"analysis",
       "a truncated state",
       [](const std::string& d) {
         const std::string ens = copy_ensemble(d);
         fs::resize_file(state0(ens), fs::file_size(state0(ens)) / 2);
         return analyse(ens, {});
       },
       {"{dir}/ens/realisation_00000/state.h5", "truncated"}},
      {"analysis",
       "a flipped payload byte in a state",
       [](const std::string& d) {
         const std::string ens = copy_ensemble(d);
         std::uint64_t at = 0;
         {
           auto f = io::h5::File::open(state0(ens));
           const auto chunks = f.root().group("contacts").storage("fn");
           REQUIRE(!chunks.empty());
           at = chunks.front().first + chunks.front().second / 2;
         }
         test::flip_byte(state0(ens), at);
         return analyse(ens, {});
       },
       {"{dir}/ens/realisation_00000/state.h5: /contacts/fn", "checksum"}},
      {"analysis",
       "a state file from another program",
       [](const std::string& d) {
         const std::string ens = copy_ensemble(d);
         auto f = io::h5::File::create(state0(ens));
         f.root().write("x", std::vector<double>{1, 2});
         f.close();
         return analyse(ens, {});
       },
       {"{dir}/ens/realisation_00000/state.h5: not a forceline file"}},
      {"analysis",
       "a text file as a state",
       [](const std::string& d) {
         const std::string ens = copy_ensemble(d);
         put(state0(ens), "x y z\n");
         return analyse(ens, {});
       },
       {"{dir}/ens/realisation_00000/state.h5: not a readable HDF5 file"}},
      {"analysis",
       "a state of a newer schema",
       [](const std::string& d) {
         const std::string ens = copy_ensemble(d);
         auto f = io::h5::File::open(state0(ens), true);
         f.root().set_attribute("schema_version", ensemble::kSchemaVersion + 1);
         f.close();
         return analyse(ens, {});
       },
       {"{dir}/ens/realisation_00000/state.h5: schema version", "newer than this forceline's"}},
      {"analysis",
       "a state that is not static",
       [](const std::string& d) {
         const std::string ens = copy_ensemble(d);
         auto f = io::h5::File::open(state0(ens), true);
         f.root().set_attribute("is_static", std::int64_t{0});
         f.close();
         return analyse(ens, {});
       },
       {"{dir}/ens/realisation_00000/state.h5: not a static state"}},
      {"analysis",
       "--bin abc",
       [](const std::string& d) {
         return analyse(copy_ensemble(d), {"--bin", "abc"});
       },
       {"--bin: expected a number, got 'abc'"}},
      {"analysis",
       "--bin -2",
       [](const std::string& d) {
         return analyse(copy_ensemble(d), {"--bin", "-2"});
       },
       {"--bin must be > 0"}},
      {"analysis",
       "--walks 1",
       [](const std::string& d) {
         return analyse(copy_ensemble(d), {"--walks", "1"});
       },
       {"--walks must be >= 2"}},
      {"analysis",
       "--walks 1e12",
       [](const std::string& d) {
         return analyse(copy_ensemble(d), {"--walks", "1e12"});
       },
       {"--walks must be <= 2147483647 (got '1e12')"}},
      {"analysis",
       "--seed -3",
       [](const std::string& d) {
         return analyse(copy_ensemble(d), {"--seed", "-3"});
       },
       {"--seed must be >= 0 (got '-3')"}},
      {"analysis",
       "--walk-force sideways",
       [](const std::string& d) {
         return analyse(copy_ensemble(d), {"--walk-force", "sideways"});
       },
       {"--walk-force: expected 'total' or 'normal', got 'sideways'"}},
      {"analysis",
       "an unknown option",
       [](const std::string& d) {
         return analyse(copy_ensemble(d), {"--bins", "2"});
       },
       {"unknown option '--bins' (see forceline analyse --help)"}},
      {"analysis",
       "--dense not a number",
       [](const std::string& d) {
         return analyse(copy_ensemble(d), {"--dense", "half"});
       },
       {"--dense: expected a number, got 'half'"}},
  };
  const std::string base = test::scratch("bad_input");
  std::map<std::string, int> per_kind;
  int n = 0;
  for (const auto& c : cases) {
    const std::string dir = base + "/case_" + std::to_string(n++);
    fs::create_directories(dir);
    INFO(std::string(c.kind) << ": " << std::string(c.what) << " (" << dir << ")");
    const auto args = c.args(dir);
    const auto before = test::listing(dir);
    const std::string log = base + "/case_" + std::to_string(n - 1) + ".log";
    const int rc = test::run_forceline(args, log);
    const std::string m = test::read_text(log);
    INFO("output: " << m);
    CHECK(rc != 0);
    CHECK(contains(m, "error: "));
    for (const auto& e : c.expect) CHECK(contains(m, replace_all(e, "{dir}", dir)));
    // no partial output: no --out folder, nothing new or changed
    CHECK(!fs::exists(dir + "/out"));
    CHECK(test::listing(dir) == before);
    ++per_kind[c.kind];
  }
  MESSAGE(n << " bad inputs: " << per_kind["experiment"] << " experiment, " << per_kind["closure"]
            << " closure, " << per_kind["analysis"] << " analysis");
  CHECK(per_kind["experiment"] >= 10);
  CHECK(per_kind["closure"] >= 10);
  CHECK(per_kind["analysis"] >= 10);
}

TEST_CASE("a run that blows up stops naming step, particles and cause, its checkpoint kept") {
  const std::string base = test::scratch("bad_input_blowup");
  // a guard tighter than the grains' impact overlaps: the first landing trips it
  auto j = test::tiny_box();
  j["max_overlap"] = 1e-4;
  const std::string exp = test::write_json(base + "/tight.json", j);
  const std::string out = base + "/out", log = base + "/run.log";
  const int rc =
      test::run_forceline({"run", exp, "--out", out, "--checkpoint-every", "0.5", "--log"}, log);
  const std::string m = test::read_text(log);
  INFO(m);
  CHECK(rc == 1);
  CHECK(contains(m, "realisation 0 failed: run failed: step "));
  CHECK(contains(m, "exceeds the guard 0.0001 d_p"));
  CHECK((contains(m, "between particles id") || contains(m, "between particle id")));
  CHECK(contains(m, "(the last checkpoint is kept)"));
  const std::string ckpt = ensemble::realisation_dir(out, 0) + "/checkpoint.h5";
  CHECK_NOTHROW(ensemble::read_checkpoint(ckpt));
  CHECK(!fs::exists(ensemble::realisation_dir(out, 0) + "/state.h5"));
}
