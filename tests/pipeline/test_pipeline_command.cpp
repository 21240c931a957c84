// `forceline pipeline` end to end on a tiny ensemble: the summary's invariants (weight
// balances, counts), every output present and readable, and a rerun that redoes nothing.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "closure/expression.hpp"
#include "ensemble/ensemble_support.hpp"
#include "io/hdf5_file.hpp"

using namespace forceline;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

// A 2-D slot silo with bumpy base and side walls, 10 d_p wide, filled with 80 grains
// (softer contacts as in test::tiny_box, so a realisation takes a few seconds).
json tiny_bumpy_silo() {
  return json::parse(R"({
    "name": "tiny_pipeline_silo", "geometry": "silo", "dimension": 2, "seed": 11,
    "contact": {"kn": 2e4}, "dt": 4e-4,
    "box": {"lo": [-7, -1, -2], "hi": [7, 1, 40]},
    "bumpy_base": {"top": 0, "x": [-5, 5]},
    "bumpy_side_walls": [{"inner": -5, "side": -1, "z": [0, 38]},
                         {"inner": 5, "side": 1, "z": [0, 38]}],
    "deposition": {"region": {"shape": "cuboid", "x": [-3.5, 3.5], "z": [14, 36]},
                   "solid_fraction": 0.2, "diameter": [0.8, 1.2], "count": 80},
    "stop": {"max_time": 200, "threshold": 1e-8, "window": 0.5}
  })");
}

bool have_h5py() {
  for (const char* py : {"/usr/bin/python3", "python3"})
    if (std::system((std::string(py) + " -c 'import h5py, matplotlib' > /dev/null 2>&1").c_str()) ==
        0)
      return true;
  return false;
}

bool is_png(const std::string& path) {
  const std::string head = test::read_text(path).substr(0, 8);
  return head == std::string("\x89PNG\r\n\x1a\n", 8);
}

}  // namespace

TEST_CASE(
    "pipeline: a tiny ensemble from JSON to summary, figures and closure, and a rerun redoes "
    "nothing") {
  const std::string dir = test::scratch("pipeline");
  const std::string exp = test::write_json(dir + "/exp.json", tiny_bumpy_silo());
  const std::string out = dir + "/out";
  const bool figures = have_h5py();
  if (!figures) {
    if (std::getenv("FORCELINE_REQUIRE_H5PY"))
      FAIL("python3 with h5py and matplotlib is required (FORCELINE_REQUIRE_H5PY=1)");
    MESSAGE("SKIPPED (figures only): python3-h5py / python3-matplotlib not installed");
  }
  std::vector<std::string> args = {"pipeline", exp,         "--out", out,     "--realisations",
                                   "2",        "--threads", "2",     "--bin", "1"};
  if (!figures) args.push_back("--no-figures");
  const std::string log1 = dir + "/first.log";
  REQUIRE(test::wait_exit(test::spawn(args, log1)) == 0);
  INFO(test::read_text(log1));

  // the summary's invariants
  const json s = json::parse(test::read_text(out + "/pipeline_summary.json"));
  CHECK(s["realisations_analysed"] == 2);
  CHECK(s["realisations_not_static"] == 0);
  // the static test both passed: the experiment's (no --stop-energy), named in summary.md
  CHECK(s["static_tests"] == json({{"total", {0, 1}}}));
  CHECK(test::read_text(out + "/summary.md").find("| total: realisations 0, 1 |") !=
        std::string::npos);
  // static states: boundary loads + sum m a_z = weight to round-off (SPEC section 2)
  CHECK(s["dem_weight_balance_worst"].get<double>() < 1e-10);
  // the exact sweep conserves the weight (boundary + stranded) to round-off
  CHECK(s["walk_conservation_worst"].get<double>() < 1e-12);
  // the closure's fluxes telescope: base + walls = weight to round-off (docs/CLOSURE.md)
  CHECK(std::fabs(s["closure_weight_balance"].get<double>()) < 1e-12);
  // the weight density is the DEM's weight spread over the volume under the surface:
  // between the loosest and densest disc packings (area fraction 0.5..0.91) times 4/pi
  // <d^3>/<d^2> (~1.02 for d in 0.8..1.2)
  const double rho_g = s["rho_g"].get<double>();
  CHECK(rho_g > 0.5 * 4 / M_PI);
  CHECK(rho_g < 0.91 * 4 / M_PI * 1.1);
  CHECK(s["drift_form"] == "sinh");  // bumpy silo: eq. 2.8a
  {
    // frictional walls: the paper's alpha = 0 where the fitted drift at the wall (x = 5)
    // points at it, else -1 (alpha = 0 would have the wall pull the grains down)
    const auto p = s["drift_params"];
    const double u_wall = p[0].get<double>() * std::sinh(p[1].get<double>() * 5.0);
    CHECK(s["wall_alpha"].get<double>() == (u_wall >= 0 ? 0.0 : -1.0));
    CHECK(s["wall_alpha_reason"].get<std::string>().find("frictional walls") == 0);
    // a fit whose b ran to an end of its range says so, in drift_fits.json and summary.md
    const json f = json::parse(test::read_text(out + "/drift_fits.json"))["fits"]["sinh"];
    const auto range = f["b_search_range"];
    const double b = p[1].get<double>();
    const bool at_end = b - range[0].get<double>() < 1e-6 || range[1].get<double>() - b < 1e-6;
    CHECK(f["b_at_search_bound"].get<bool>() == at_end);
    CHECK((test::read_text(out + "/summary.md").find("b ran to the end of its search range") !=
           std::string::npos) == at_end);
  }
  bool compared_base = false;
  for (const auto& r : s["closure_vs_dem"])
    if (r["quantity"] == "base_sigma_zz") compared_base = r["points"].get<int>() > 0;
  CHECK(compared_base);

  // files present and readable
  for (const char* f :
       {"/summary.md", "/summary.json", "/drift_fits.json", "/free_surface.csv",
        "/closure/closure.json", "/closure/compare_dem.csv", "/closure/compare_rw.csv"})
    CHECK_MESSAGE(fs::exists(out + f), (out + f));
  for (const char* f : {"/analysis.h5", "/analysis_total.h5", "/closure/closure.h5"}) {
    INFO((out + f));
    CHECK_NOTHROW(io::h5::File::open(out + f));
  }
  {
    // the variance curve behind D: the CSV holds the analysis' depths, and the straight fit
    // of its rows over the analysis' fit range gives back its D_x (to the CSV's 12 digits)
    const auto a = io::h5::File::open(out + "/analysis.h5");
    const auto g = a.root().group("diffusivity");
    const auto depth = g.read<double>("depth");
    const double lo = g.number_attribute("fit_lo"), hi = g.number_attribute("fit_hi");
    std::istringstream csv(test::read_text(out + "/analysis_diffusivity.csv"));
    std::string line;
    std::getline(csv, line);
    CHECK(line == "depth,var_x,var_y,groups");
    std::size_t rows = 0;
    int n = 0;
    double sx = 0, sxx = 0, sv = 0, sxv = 0;
    while (std::getline(csv, line)) {
      double z = 0, vx = 0, vy = 0;
      long long groups = 0;
      REQUIRE(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lld", &z, &vx, &vy, &groups) == 4);
      REQUIRE(rows < depth.size());
      CHECK(z == doctest::Approx(depth[rows]).epsilon(1e-11));
      ++rows;
      if (groups == 0 || z < lo || z > hi) continue;
      CHECK(vx >= 0);
      ++n, sx += z, sxx += z * z, sv += vx, sxv += z * vx;
    }
    CHECK(rows == depth.size());
    REQUIRE(n >= 2);
    const double D = 0.5 * (n * sxv - sx * sv) / (n * sxx - sx * sx);
    CHECK(D == doctest::Approx(g.number_attribute("D_x")).epsilon(1e-8));
    CHECK(D > 0);  // the walks spread as they descend
  }

  const std::string md = test::read_text(out + "/summary.md");
  CHECK(md.find("DEM weight balance") != std::string::npos);
  if (figures) {
    for (const char* png :
         {"force_lines.png", "drift.png", "tractions.png", "silo_stress.png", "diffusivity.png",
          "force_lines_normal_total.png", "static_state.png"}) {
      const std::string p = out + "/figures/" + png;
      CHECK_MESSAGE(is_png(p), (p));
      CHECK(md.find(png) != std::string::npos);
    }
  }

  // a rerun: the run skips both realisations, the analysis and figures are up to date, and
  // the analysis file is not rewritten
  const auto mtime = fs::last_write_time(out + "/analysis.h5");
  const std::string log2 = dir + "/second.log";
  REQUIRE(test::wait_exit(test::spawn(args, log2)) == 0);
  const std::string second = test::read_text(log2);
  INFO(second);
  CHECK(second.find("2 done earlier") != std::string::npos);
  CHECK(second.find("[analyse] up to date") != std::string::npos);
  if (figures) CHECK(second.find("[figures] up to date") != std::string::npos);
  CHECK(fs::last_write_time(out + "/analysis.h5") == mtime);

  // other analysis settings redo the analysis (and only what follows it)
  args[9] = "1.5";
  const std::string log3 = dir + "/third.log";
  REQUIRE(test::wait_exit(test::spawn(args, log3)) == 0);
  const std::string third = test::read_text(log3);
  CHECK(third.find("[analyse] 2 static states") != std::string::npos);

  // --wall-alpha A: the analysis is up to date, the closure takes A (eq. 2.6: the walls carry
  // sigma_xz = (1 + A) u sigma_zz); at A = -1 they carry nothing and the base the whole weight
  const auto closure_loads = [&] {
    std::map<std::string, double> loads;
    std::istringstream csv(test::read_text(out + "/closure/closure_summary.csv"));
    std::string line;
    while (std::getline(csv, line)) {
      const auto comma = line.find(',');
      if (comma != std::string::npos && line != "key,value")
        loads[line.substr(0, comma)] = std::stod(line.substr(comma + 1));
    }
    return loads;
  };
  args.insert(args.end(), {"--no-run", "--wall-alpha", "0.5"});
  for (const char* alpha : {"0.5", "-1"}) {
    args.back() = alpha;
    const std::string log4 = dir + "/alpha_" + alpha + ".log";
    REQUIRE(test::wait_exit(test::spawn(args, log4)) == 0);
    const std::string text = test::read_text(log4);
    INFO(text);
    CHECK(text.find("[analyse] up to date") != std::string::npos);
    CHECK(text.find("wall condition alpha = " + std::string(alpha) + ": given (--wall-alpha)") !=
          std::string::npos);
    const double a = std::stod(alpha);
    CHECK(json::parse(test::read_text(out + "/closure/closure.json"))["geometry"]["wall_alpha"] ==
          a);
    CHECK(json::parse(test::read_text(out + "/pipeline_summary.json"))["wall_alpha"] == a);
    auto loads = closure_loads();
    REQUIRE(loads.count("weight") == 1);
    const double walls = loads["wall_load_left"] + loads["wall_load_right"];
    if (a == -1) {
      // a sum of fluxes that vanish exactly: zero to round-off of the weight
      CHECK(std::fabs(walls) < 1e-12 * loads["weight"]);
      CHECK(loads["base_load"] == doctest::Approx(loads["weight"]).epsilon(1e-12));
    } else {
      CHECK(std::fabs(walls) > 1e-6 * loads["weight"]);  // the fitted u is not 0 at the walls
    }
  }

  // --drift-form exponential_axis: the closure's drift is the fitted a x + B (exp(b x) - 1),
  // 0 on the centre line (the expression the pipeline writes, read back by the closure's
  // parser, against the test's own evaluation of the parameters in drift_fits.json)
  args.insert(args.end(), {"--drift-form", "exponential_axis"});
  const std::string log5 = dir + "/exponential_axis.log";
  REQUIRE(test::wait_exit(test::spawn(args, log5)) == 0);
  INFO(test::read_text(log5));
  CHECK(json::parse(test::read_text(out + "/pipeline_summary.json"))["drift_form"] ==
        "exponential_axis");
  const auto p =
      json::parse(test::read_text(out + "/drift_fits.json"))["fits"]["exponential_axis"]["params"];
  REQUIRE(p.size() == 3);
  const double a = p[0].get<double>(), B = p[1].get<double>(), b = p[2].get<double>();
  const closure::Expression u(
      json::parse(test::read_text(out + "/closure/closure.json"))["drift"]["expression"]
          .get<std::string>());
  CHECK(u({}) == 0.0);
  for (double x : {0.01, 1.0, 2.5, 5.0}) {
    closure::Variables v;
    v.x = x;
    const double ref = a * x + B * std::expm1(b * x);
    // parameters printed to 17 digits, and exp(b x) - 1 against expm1: each a few ulps of
    // its term, so 1e-13 of the terms' size is a bound with room, not a fitted tolerance
    CHECK(std::fabs(u(v) - ref) <=
          1e-13 * (std::fabs(a * x) + std::fabs(B) * (std::exp(b * x) + 1)));
  }

  // --drift-range LO:HI: the fits read only the bins with LO <= x <= HI (at --bin 1 the
  // half-width of 5 holds 5 bins, and 0:3.2 keeps the three inner ones); the linear fit
  // a x is then sum x u / sum x^2 over those bins
  args[9] = "1";
  args.back() = "linear";
  args.insert(args.end(), {"--drift-range", "0:3.2"});
  const std::string log6 = dir + "/drift_range.log";
  REQUIRE(test::wait_exit(test::spawn(args, log6)) == 0);
  {
    INFO(test::read_text(log6));
    const json f = json::parse(test::read_text(out + "/drift_fits.json"));
    CHECK(f["fit_range"] == json::array({0.0, 3.2}));
    const auto c = f["profile"]["coordinate"].get<std::vector<double>>();
    const auto uu = f["profile"]["u"];
    double sxu = 0, sxx = 0;
    int inside = 0, outside = 0;
    for (std::size_t q = 0; q < c.size(); ++q) {
      if (!uu[q].is_number()) continue;  // no walks there
      if (c[q] > 3.2) {
        ++outside;
        continue;
      }
      ++inside, sxu += c[q] * uu[q].get<double>(), sxx += c[q] * c[q];
    }
    REQUIRE(outside > 0);  // else the range would leave nothing out
    CHECK(f["fits"]["linear"]["points"] == inside);
    // one least-squares solve against the test's sums: round-off of a few terms
    CHECK(f["fits"]["linear"]["params"][0].get<double>() ==
          doctest::Approx(sxu / sxx).epsilon(1e-12));
    CHECK(json::parse(test::read_text(out + "/pipeline_summary.json"))["drift_fit_range"] ==
          json::array({0.0, 3.2}));
    CHECK(test::read_text(out + "/summary.md").find("(--drift-range)") != std::string::npos);
  }
  // a range that leaves fewer than 3 bins says so; one with LO >= HI is refused at once
  args.back() = "0:1.2";
  const std::string log7 = dir + "/drift_range_narrow.log";
  CHECK(test::wait_exit(test::spawn(args, log7)) != 0);
  CHECK(test::read_text(log7).find("a wider --drift-range") != std::string::npos);
  args.back() = "3:1";
  const std::string log8 = dir + "/drift_range_bad.log";
  CHECK(test::wait_exit(test::spawn(args, log8)) != 0);
  CHECK(test::read_text(log8).find("--drift-range LO:HI needs 0 <= LO < HI, got 3:1") !=
        std::string::npos);
}

TEST_CASE("pipeline: a bad experiment is rejected before anything is written") {
  const std::string dir = test::scratch("pipeline_bad");
  auto j = tiny_bumpy_silo();
  j["deposition"]["diameter"] = {-1, 1};
  const std::string exp = test::write_json(dir + "/bad.json", j);
  const std::string log = dir + "/log";
  CHECK(test::wait_exit(
            test::spawn({"pipeline", exp, "--out", dir + "/out", "--no-figures"}, log)) == 1);
  const std::string text = test::read_text(log);
  INFO(text);
  CHECK(text.find("bad.json") != std::string::npos);
  CHECK(text.find("/deposition/diameter") != std::string::npos);
  CHECK(!fs::exists(dir + "/out"));
}

TEST_CASE("pipeline --no-run: analyses the finished realisations of an unfinished ensemble") {
  // what a user does while the shards of a long ensemble still run: shard 1 of 2 has
  // finished realisation 0, realisation 1 has not started
  const std::string dir = test::scratch("pipeline_no_run");
  const std::string exp = test::write_json(dir + "/exp.json", tiny_bumpy_silo());
  const std::string out = dir + "/out";
  const std::string none = dir + "/none.log";  // no ensemble in DIR yet: refused, nothing made
  CHECK(test::wait_exit(
            test::spawn({"pipeline", exp, "--out", out, "--no-run", "--no-figures"}, none)) == 1);
  CHECK(test::read_text(none).find("no ensemble to resume") != std::string::npos);
  CHECK(!fs::exists(out));
  REQUIRE(test::wait_exit(test::spawn(
              {"run", exp, "--out", out, "--realisations", "2", "--shard", "1/2", "--threads", "1"},
              dir + "/shard.log")) == 0);
  const std::string log = dir + "/no_run.log";
  CHECK(test::wait_exit(
            test::spawn({"pipeline", exp, "--out", out, "--no-run", "--no-figures", "--bin", "1"},
                        log)) == 3);  // 3: a realisation left out
  const std::string text = test::read_text(log);
  INFO(text);
  CHECK(text.find("not run (--no-run): 1 static, 0 not static, 1 not finished, 0 failed") !=
        std::string::npos);
  CHECK(!fs::exists(out + "/realisation_00001/state.h5"));  // nothing was run
  const json s = json::parse(test::read_text(out + "/pipeline_summary.json"));
  CHECK(s["realisations_analysed"] == 1);
  CHECK(s["realisations_not_finished"] == 1);
  CHECK(s["dem_weight_balance_worst"].get<double>() < 1e-10);  // analysed as usual
  const json run = json::parse(test::read_text(out + "/summary.json"));
  CHECK(run["static"] == 1);
  CHECK(run["interrupted"] == json::array({1}));
  CHECK(run["per_realisation"][0]["particles"].get<int>() > 0);  // read from its state
  CHECK(test::read_text(out + "/summary.md").find("1 not finished, left out") != std::string::npos);

  // a bin too coarse for the silo's half-width of 5 leaves the drift fit fewer than 3
  // points: the error says so and what to change, and the summary already written stays
  const std::string coarse = dir + "/coarse.log";
  CHECK(test::wait_exit(test::spawn(
            {"pipeline", exp, "--out", out, "--no-run", "--no-figures", "--bin", "4"}, coarse)) ==
        1);
  const std::string coarse_text = test::read_text(coarse);
  INFO(coarse_text);
  CHECK(coarse_text.find("drift fit 'sinh' failed") != std::string::npos);
  CHECK(coarse_text.find("(bin 4 d_p over a half-width of 5 d_p)") != std::string::npos);
  CHECK(coarse_text.find("rerun with a finer bin (--bin 2)") != std::string::npos);
  CHECK(json::parse(test::read_text(out + "/pipeline_summary.json"))["realisations_analysed"] == 1);

  // realisation 1 stopped by a time limit: left out, or with --allow-not-static analysed
  // and named as not static in the log, summary.md and the JSON's static tests
  REQUIRE(test::wait_exit(test::spawn({"run", exp, "--out", out, "--realisations", "2", "--shard",
                                       "2/2", "--threads", "1", "--max-time", "20"},
                                      dir + "/shard2.log")) == 3);  // 3: not static
  const std::string allow = dir + "/allow.log";
  const int allow_rc =
      test::wait_exit(test::spawn({"pipeline", exp, "--out", out, "--no-run", "--no-figures",
                                   "--bin", "1", "--allow-not-static"},
                                  allow));
  {
    const std::string allow_text = test::read_text(allow);
    INFO(allow_text);
    CHECK(allow_rc == 0);  // nothing left out (3 is for realisations left out)
    CHECK(allow_text.find("[analyse] 1 static state and 1 not static (--allow-not-static)") !=
          std::string::npos);
    const json a = json::parse(test::read_text(out + "/pipeline_summary.json"));
    CHECK(a["realisations_analysed"] == 2);
    CHECK(a["static_tests"] ==
          json({{"total", {0}}, {"not static under the total test (--allow-not-static)", {1}}}));
  }

  // a state that is not this realisation's (copied in by hand) is reported, not analysed
  fs::create_directories(out + "/realisation_00001");
  fs::copy_file(out + "/realisation_00000/state.h5", out + "/realisation_00001/state.h5",
                fs::copy_options::overwrite_existing);
  const std::string stray = dir + "/stray.log";
  CHECK(test::wait_exit(
            test::spawn({"pipeline", exp, "--out", out, "--no-run", "--no-figures"}, stray)) == 1);
  const std::string stray_text = test::read_text(stray);
  INFO(stray_text);
  CHECK(stray_text.find("realisation_00001/state.h5: belongs to another experiment or "
                        "realisation") != std::string::npos);
}
