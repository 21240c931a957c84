// The code blocks of the docs that a user runs, run on a state the suite makes. First
// docs/FORMATS.md's h5py reader: on a tiny silo with a bumpy base, the loads it computes
// from the frozen spheres' contacts and the analytic walls balance the grains' weight.
#include <doctest/doctest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "ensemble/ensemble_support.hpp"
#include "ensemble/experiment.hpp"
#include "ensemble/realisation_runner.hpp"
#include "ensemble/state_file.hpp"

using namespace forceline;

namespace {

// The first ```python block after the heading `heading` of a docs file.
std::string python_block(const std::string& doc, const std::string& heading) {
  const std::string text = test::read_text(std::string(FORCELINE_SOURCE_DIR) + "/docs/" + doc);
  const auto h = text.find("\n" + heading + "\n");
  REQUIRE(h != std::string::npos);
  const auto a = text.find("```python\n", h);
  REQUIRE(a != std::string::npos);
  const auto b = text.find("\n```", a + 10);
  REQUIRE(b != std::string::npos);
  return text.substr(a + 10, b - a - 10 + 1);
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (auto k = s.find(from); k != std::string::npos; k = s.find(from, k + to.size()))
    s.replace(k, from.size(), to);
  return s;
}

}  // namespace

TEST_CASE("docs/FORMATS.md's h5py reader balances a bumpy base's load against the weight") {
  const std::string python = test::python_with_h5py();
  if (python.empty()) return;
  // the tiny box on a bumpy base (frozen spheres, as every example's) between plane walls
  nlohmann::json j = test::tiny_box();
  j["walls"] = nlohmann::json::parse(R"([
      {"type": "plane", "name": "left", "axis": "x", "position": -4.5},
      {"type": "plane", "name": "right", "axis": "x", "position": 4.5}])");
  j["bumpy_base"] = {{"top", 1.0}, {"x", {-4.5, 4.5}}};
  const ensemble::Experiment e = ensemble::read_experiment(j, "tiny_bumpy.json");
  const ensemble::ParticleState s = test::tiny_state(e);
  const std::string dir = test::scratch("docs_formats");
  std::filesystem::create_directories(dir + "/realisation_00000");
  ensemble::write_state(dir + "/realisation_00000/state.h5", s);

  const std::string block = python_block("FORMATS.md", "## Reading a state with h5py");
  // argv: the file the loads go to (the script is written beside it), then DIR
  const std::string out = dir + "/loads.txt";
  const std::string script =
      "import sys\n" + replace_all(block, "\"DIR/", "sys.argv[2] + \"/") +
      "print(base_load, side_load, wall_load.sum(), weight, residual, frozen.sum(),\n"
      "      file=open(sys.argv[1], 'w'))\n";
  REQUIRE(test::run_h5py(python, script, out + " " + dir));
  std::istringstream in(test::read_text(out));
  double base = NAN, side = NAN, walls = NAN, weight = NAN, residual = NAN, frozen = 0;
  in >> base >> side >> walls >> weight >> residual >> frozen;
  CAPTURE(test::read_text(out));
  CHECK(frozen > 0);
  CHECK(base > 0.5 * weight);  // the base carries most of it, the smooth walls' friction the rest
  CHECK(side == 0);            // no bumpy side walls here
  // a balance of the same forces summed two ways: round-off of ~100 terms of O(weight)
  CHECK(std::fabs(base + side + walls - weight - residual) < 1e-12 * weight);
}
