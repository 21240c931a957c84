// The closure's JSON schema both ways: from_json(to_json(c)) rebuilds every example and the
// pipeline's form field for field (and solves to the same bits), and the document the
// pipeline writes (pipeline/closure_config.cpp, closure::to_json of its config) comes back from
// to_json byte for byte.
#include <doctest/doctest.h>

#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "closure/config.hpp"
#include "closure/solver.hpp"

using namespace forceline::closure;
using nlohmann::json;

namespace {

void check_same(const PiecewiseLinear& a, const PiecewiseLinear& b) {
  CHECK(a.z == b.z);
  CHECK(a.v == b.v);
}

void check_same(const Field& a, const Field& b) {
  CHECK(a.description() == b.description());
  CHECK(a.is_constant() == b.is_constant());
  const Field::Source &s = a.source(), &t = b.source();
  CHECK(s.kind == t.kind);
  CHECK(s.value == t.value);
  CHECK(s.text == t.text);
  REQUIRE((s.table == nullptr) == (t.table == nullptr));
  if (s.table) {
    CHECK(s.table->x == t.table->x);
    CHECK(s.table->z == t.table->z);
    CHECK(s.table->values == t.table->values);
    CHECK(s.table->lateral_scaled_by_Rz == t.table->lateral_scaled_by_Rz);
  }
  for (const Variables v : {Variables{0.5, 1.0, 10.0, 8.0, 20.0}, Variables{3.0, 7.0, 90, 40, 30}})
    CHECK(a(v) == b(v));
}

void check_same(const ClosureConfig& a, const ClosureConfig& b) {
  CHECK(a.name == b.name);
  CHECK(a.description == b.description);
  CHECK(a.output.hdf5 == b.output.hdf5);
  CHECK(a.output.csv == b.output.csv);
  CHECK(a.output.csv_field == b.output.csv_field);
  const Problem &p = a.problem, &q = b.problem;
  const Geometry &g = p.geometry, &h = q.geometry;
  CHECK(g.kind == h.kind);
  CHECK(g.coordinates == h.coordinates);
  CHECK(g.depth == h.depth);
  CHECK(g.radius == h.radius);
  check_same(g.left, h.left);
  check_same(g.right, h.right);
  for (const auto& [l, r] : {std::pair{g.left_boundary, h.left_boundary},
                             std::pair{g.right_boundary, h.right_boundary}}) {
    CHECK(l.kind == r.kind);
    CHECK(l.alpha == r.alpha);
  }
  CHECK(g.angle_deg == h.angle_deg);
  CHECK(g.surface_x == h.surface_x);
  CHECK(g.surface_h == h.surface_h);
  check_same(p.drift, q.drift);
  check_same(p.diffusivity, q.diffusivity);
  CHECK(p.rho_g == q.rho_g);
  CHECK(p.lateral_cells == q.lateral_cells);
  CHECK(p.depth_steps == q.depth_steps);
  CHECK(p.scheme == q.scheme);
  CHECK(p.startup_steps == q.startup_steps);
  CHECK(p.z_start == q.z_start);
  CHECK(p.store_every == q.store_every);
  REQUIRE(static_cast<bool>(p.initial) == static_cast<bool>(q.initial));
  REQUIRE(a.top_load.has_value() == b.top_load.has_value());
  if (a.top_load) check_same(*a.top_load, *b.top_load);
  if (p.initial)
    for (double x : {0.0, 0.5 * g.right(0.0), g.right(0.0)}) CHECK(p.initial(x) == q.initial(x));
}

bool same_bits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
}

// c, written and read back: the same configuration, and (on a coarse grid) the same solution.
void check_round_trip(ClosureConfig c) {
  const json j = to_json(c);
  INFO(j.dump(1));
  const ClosureConfig back = from_json(j, "closure.json");
  check_same(c, back);
  CHECK(to_json(back) == j);
  c.problem.lateral_cells = 12;
  c.problem.depth_steps = 30;
  ClosureConfig coarse = from_json(to_json(c), "closure.json");
  const Solution s = solve(c.problem), t = solve(coarse.problem);
  CHECK(same_bits(s.sigma_zz, t.sigma_zz));
  CHECK(same_bits(s.sigma_xz, t.sigma_xz));
  CHECK(s.base_load == t.base_load);
}

// The document the pipeline writes as closure.json (pipeline/closure_config.cpp), with its
// keys and value types.
json pipeline_json(const json& geometry, const std::string& drift) {
  return {{"name", "closure"},
          {"description",
           "built by forceline pipeline from the ensemble of test: measured free surface, "
           "fitted drift (sinh), measured D, rho g = mean weight of the grains / volume under "
           "the surface"},
          {"geometry", geometry},
          {"drift", {{"expression", drift}}},
          {"diffusivity", 1.3870451219393104},
          {"rho_g", 1.0734297736473839},
          {"grid", {{"lateral_cells", 200}, {"depth_steps", 1000}}}};
}

const std::vector<double> pile_x = {0.0, 1.5, 2.5, 3.5, 4.5, 5.5, 6.5, 7.5, 8.5, 9.5, 10.25};
const std::vector<double> pile_h = {4.0171298034851134,
                                    3.8312207006066297,
                                    3.5144039226304716,
                                    3.1927071404926735,
                                    2.8377119101312917,
                                    2.4850963773537645,
                                    2.0916473349787447,
                                    1.7155022219430532,
                                    1.3023891126624393,
                                    0.90873437916231012,
                                    0.5};

std::vector<json> pipeline_documents() {
  const std::vector<double> silo_x = {0.0, 2.5, 5.5, 8.5, 11.5, 14.5, 17.5, 20.0};
  const std::vector<double> silo_h = {
      20.310541322128791, 20.899178710405474, 21.760035826463113, 22.547214637271739,
      23.380109719711543, 24.170963130716345, 25.003119003119003, 25.5};
  return {
      pipeline_json({{"kind", "silo"},
                     {"coordinates", "cartesian"},
                     {"half_width", 10.5},
                     {"height", 37.829101562500004},
                     {"wall_alpha", -1.0},
                     {"symmetric", true}},
                    "0.028476108197911599*sinh(0.23151419870419357*x)"),
      pipeline_json({{"kind", "silo"},
                     {"coordinates", "cartesian"},
                     {"half_width", 10.0},
                     {"height", 52.25},
                     {"wall_alpha", 0.0},
                     {"symmetric", true}},
                    "0.011029283744823474*x"),
      pipeline_json({{"kind", "pile"},
                     {"coordinates", "cartesian"},
                     {"surface", {{"x", pile_x}, {"h", pile_h}}}},
                    "0.15319999999999998*(x/R)^0.47299999999999998"),
      pipeline_json({{"kind", "pile"},
                     {"coordinates", "axisymmetric"},
                     {"surface", {{"x", pile_x}, {"h", pile_h}}}},
                    "0.1*(x/(Rz+1e-300))+-0.05*(x/(Rz+1e-300))^2+0.0125*(x/(Rz+1e-300))^3"),
      pipeline_json({{"kind", "inward_silo"},
                     {"surface", {{"x", silo_x}, {"h", silo_h}}},
                     {"wall_alpha", 0.0}},
                    "-0.0125*x+0.003*(exp(0.0915*x)-1)"),
  };
}

}  // namespace

TEST_CASE("closure JSON: every example reads back from to_json as the same configuration") {
  namespace fs = std::filesystem;
  int n = 0;
  for (const auto& entry :
       fs::directory_iterator(fs::path(FORCELINE_SOURCE_DIR) / "examples" / "closure")) {
    if (entry.path().extension() != ".json") continue;
    INFO(entry.path().string());
    check_round_trip(load_config(entry.path().string()));
    ++n;
  }
  CHECK(n >= 7);
}

TEST_CASE("closure JSON: keys the examples leave out round trip too") {
  const std::string geometry =
      R"("geometry": {"kind": "periodic", "x_min": -4.5, "x_max": 5.25, "height": 12},)";
  const ClosureConfig c = parse_config("{" + geometry + R"(
      "drift": {"table": {"x": [0, 2, 5], "z": [0, 10], "values": [[0, 0.1, 0.2], [0, 0.3, 0.7]]}},
      "diffusivity": {"expression": "1.41 + 0.01 * z"},
      "rho_g": 0.75, "top_load": {"expression": "2 + 0.5 * x"},
      "grid": {"lateral_cells": 40, "depth_steps": 60, "store_every": 3},
      "scheme": {"depth": "backward_euler", "startup_steps": 0},
      "output": {"csv": false}})",
                                       "/a/periodic_case.json");
  CHECK(c.name == "periodic_case");
  check_round_trip(c);
  // a default-grid file: to_json writes Problem's defaults, 200 and 1000
  const ClosureConfig d = parse_config(
      R"({"geometry": {"kind": "silo", "coordinates": "axisymmetric", "radius": 8, "height": 30},
          "drift": {"table": {"x": [0, 0.5, 1], "values": [0, 0.1, 0.2], "lateral": "x/Rz"}},
          "rho_g": 1})",
      "round.json");
  CHECK(to_json(d)["grid"] == json({{"lateral_cells", 200}, {"depth_steps", 1000}}));
  CHECK(to_json(d)["diffusivity"] == json(1.41));
  check_round_trip(d);
  check_round_trip(parse_config(
      R"({"geometry": {"kind": "silo", "coordinates": "cartesian", "half_width": 6, "height": 30,
          "symmetric": false, "wall_alpha": -0.5}, "drift": 0.02, "rho_g": 1})",
      "full.json"));
}

TEST_CASE("closure JSON: the pipeline's closure.json comes back from to_json byte for byte") {
  for (const json& j : pipeline_documents()) {
    const std::string text = j.dump(1);
    INFO(text);
    const ClosureConfig c = from_json(j, "/run/closure/closure.json");
    CHECK(c.source_text == text + "\n");  // what the pipeline writes to closure.json
    CHECK(to_json(c).dump(1) == text);
    CHECK(to_json(parse_config(text + "\n", "closure.json")).dump(1) == text);
    check_round_trip(c);
  }
}

TEST_CASE("closure JSON: what was made in code has no JSON form") {
  ClosureConfig c = parse_config(
      R"({"geometry": {"kind": "silo", "coordinates": "cartesian", "half_width": 6, "height": 30},
          "drift": 0.02, "rho_g": 1})",
      "code.json");
  ClosureConfig f = c;
  f.problem.drift = Field::function([](const Variables& v) { return 0.01 * v.x; }, "0.01 x");
  CHECK_THROWS_AS(to_json(f), std::invalid_argument);
  ClosureConfig g = c;
  g.problem.geometry = Geometry::channel(Coordinates::cartesian, 0, 5, 10, Boundary{}, Boundary{});
  CHECK_THROWS_AS(to_json(g), std::invalid_argument);
  ClosureConfig i = c;
  i.problem.initial = [](double) { return 1.0; };
  CHECK_THROWS_AS(to_json(i), std::invalid_argument);
}
