// The JSON front end: every rejection names the file and the key path; accepted files round
// trip into the problem; outputs appear only complete; the comparison reads plain arrays.
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "closure/comparison.hpp"
#include "closure/config.hpp"
#include "closure/expression.hpp"
#include "closure/output.hpp"
#include "closure/solver.hpp"

using namespace forceline::closure;

namespace {

const std::string base_json = R"({
  "geometry": {"kind": "silo", "coordinates": "cartesian", "half_width": 10, "height": 50},
  "drift": {"preset": "bumpy_silo"},
  "rho_g": 1.0,
  "grid": {"lateral_cells": 20, "depth_steps": 50}
})";

std::string error_of(const std::string& text) {
  try {
    parse_config(text, "/some/dir/closure.json");
  } catch (const forceline::io::ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("config: a valid file builds the problem") {
  const ClosureConfig c = parse_config(base_json, "/some/dir/closure.json");
  CHECK(c.name == "closure");
  CHECK(c.problem.lateral_cells == 20);
  CHECK(c.problem.geometry.right_boundary.kind == BoundaryKind::wall);
  CHECK(c.problem.drift(Variables{10, 0, 10, 10, 50}) == doctest::Approx(0.17 * std::sinh(1.35)));
  CHECK(c.problem.diffusivity(Variables{}) == 1.41);  // the paper's D is the default
}

TEST_CASE("config: rejections name the file and the key path") {
  CHECK(error_of(R"({"geometry": {"kind": "silo", "coordinates": "cartesian", "half_width": 10,
    "height": 50}, "drift": {"preset": "bumpy_silo", "a": 1}, "rho_g": 1})") ==
        "closure.json: /drift/a: unknown key (misspelt?)");
  CHECK(error_of(R"({"geometry": {"kind": "silo", "coordinates": "cartesian", "half_width": 10,
    "height": 50}, "drift": 0.1, "rho_g": "heavy"})") ==
        "closure.json: /rho_g: expected a number, got string");
  CHECK(error_of(R"({"geometry": {"kind": "silo", "coordinates": "cartesian", "half_width": -1,
    "height": 50}, "drift": 0.1, "rho_g": 1})")
            .rfind("closure.json: /geometry/half_width: out of range", 0) == 0);
  CHECK(error_of(R"({"geometry": {"kind": "pile", "radius": 90, "angle_of_repose_deg": 95},
    "drift": 0.1, "rho_g": 1})")
            .rfind("closure.json: /geometry/angle_of_repose_deg: out of range", 0) == 0);
  CHECK(error_of(R"({"geometry": {"kind": "tower"}, "drift": 0.1, "rho_g": 1})")
            .rfind("closure.json: /geometry/kind: 'tower' is not one of", 0) == 0);
  CHECK(error_of(base_json.substr(0, base_json.size() - 1) + R"(, "extra": 1})") ==
        "closure.json: /extra: unknown key (misspelt?)");
  CHECK(
      error_of(R"({"geometry": {"kind": "silo", "coordinates": "cartesian", "half_width": 10,
    "height": 50}, "drift": {"expression": "0.1 * q"}, "rho_g": 1})")
          .rfind(
              "closure.json: /drift/expression: expression \"0.1 * q\", column 7: unknown name 'q'",
              0) == 0);
  CHECK(error_of(R"({"geometry": {"kind": "silo", "coordinates": "cartesian", "half_width": 10,
    "height": 50}, "drift": {"table": {"x": [0, 1], "values": [0, 1, 2]}}, "rho_g": 1})")
            .rfind("closure.json: /drift/table: table: values has 3 entries", 0) == 0);
  CHECK(error_of(R"({"geometry": {"kind": "silo", "coordinates": "cartesian", "half_width": 10,
    "height": 50}, "drift": 0.1, "rho_g": 1, "grid": {"lateral_cells": 2.5}})") ==
        "closure.json: /grid/lateral_cells: expected an integer, got number");
  CHECK(error_of(R"({"geometry": {"kind": "pile", "radius": 90, "angle_of_repose_deg": 20},
    "drift": 0.1, "rho_g": 1, "top_load": 3})")
            .rfind("closure.json: /top_load:", 0) == 0);
  CHECK(error_of("{not json").rfind("closure.json:1:3: JSON syntax error", 0) == 0);
  CHECK(error_of(R"({"geometry": {"kind": "pile", "surface": {"x": [0, 1, 2], "h": [3, 3, 1]}},
    "drift": 0.1, "rho_g": 1})")
            .find("strictly decreasing") != std::string::npos);
}

TEST_CASE("expressions: precedence, right-associative powers, functions") {
  const Variables v{2.0, 3.0, 90.0, 4.0, 5.0};
  CHECK(Expression("1 + 2 * x ^ 2 ^ 1")(v) == doctest::Approx(9.0));
  CHECK(Expression("-x^2")(v) == doctest::Approx(-4.0));
  CHECK(Expression("pow(r, 0.5) * sinh(z) / Rz - max(H, 1) + exp(0)")(v) ==
        doctest::Approx(std::sqrt(2.0) * std::sinh(3.0) / 4.0 - 5.0 + 1.0));
  CHECK(Expression("2e-3*x")(v) == doctest::Approx(4e-3));
  CHECK_THROWS_AS(Expression("1 +"), std::invalid_argument);
  CHECK_THROWS_AS(Expression("sinh 2"), std::invalid_argument);
}

TEST_CASE("tables: bilinear interpolation, clamped, and scaled by R_z") {
  Table t;
  t.x = {0, 1};
  t.z = {0, 10};
  t.values = {0, 1, 10, 11};
  t.validate();
  CHECK(t(0.5, 5) == doctest::Approx(5.5));
  CHECK(t(2.0, 20) == doctest::Approx(11.0));  // clamped beyond the last nodes
  t.z.clear();
  t.values = {0, 2};
  t.lateral_scaled_by_Rz = true;
  const Field f = Field::table(t);
  CHECK(f(Variables{3, 0, 90, 6, 1}) == doctest::Approx(1.0));  // s = 3/6
}

TEST_CASE("outputs: HDF5 and CSV written whole, no temporaries left, comparison by arrays") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(FORCELINE_BINARY_DIR) / "test_closure_out";
  fs::remove_all(dir);
  ClosureConfig c = parse_config(base_json, "janssen.json");
  const Solution s = solve(c.problem);
  const auto written = write_outputs(s, c, dir.string(), "test");
  CHECK(written.size() == 4);
  for (const auto& entry : fs::directory_iterator(dir))
    CHECK(entry.path().filename().string().find(".tmp.") == std::string::npos);
  CHECK(fs::file_size(dir / "janssen.h5") > 1000);

  // Measured data made from the model itself (so the differences are interpolation only)
  // plus one point shifted by 1: the comparison must report exactly that point. The first
  // point has a zero error (an empty DEM bin): it counts in L2, not in chi^2.
  const Eigen::Index last = s.levels() - 1;
  {
    std::ofstream csv(dir / "dem.csv");
    csv << "quantity,coordinate,value,stderr\n";
    for (Eigen::Index j = 0; j < s.sigma_zz.cols(); ++j)
      csv << "base_sigma_zz," << s.x_centres(last, j) << ','
          << s.sigma_zz(last, j) + (j == 3 ? 1.0 : 0.0) << (j == 0 ? ",0\n" : ",0.5\n");
    csv.precision(17);
    csv << "wall_shear," << 50.0 - s.z[10] << ',' << s.wall_shear_right[10] << ",\n";
    csv << "mean_sigma_zz,500," << 1.0 << ",\n";  // above the free surface: skipped
  }
  const auto obs = read_observations((dir / "dem.csv").string());
  REQUIRE(obs.size() == 3);
  const auto rows = compare(s, 50.0, obs);
  CHECK(rows[0].quantity == "base_sigma_zz");
  // CSV text holds 6 significant digits by default: differences ~1e-5 besides the shift.
  CHECK(rows[0].max_abs == doctest::Approx(1.0).epsilon(1e-4));
  CHECK(rows[0].l2 == doctest::Approx(1.0 / std::sqrt(20.0)).epsilon(1e-3));
  CHECK(rows[0].points == 20);
  CHECK(rows[0].chi2_per_point == doctest::Approx(4.0 / 19).epsilon(1e-3));
  CHECK(rows[0].chi2_points == 19);
  CHECK(rows[1].max_abs < 1e-12);             // 17 digits written
  CHECK(std::isnan(rows[1].chi2_per_point));  // no point with an error
  CHECK(rows[1].chi2_points == 0);
  CHECK(rows[2].points == 0);
  CHECK(rows[2].skipped == 1);
  CHECK_THROWS_AS(read_observations((dir / "missing.h5").string()), std::runtime_error);
}
