// The model JSON is validated: every error names the file and the key path.
#include <doctest/doctest.h>

#include "ensemble/model_config.hpp"

using namespace forceline;

namespace {

std::string error_of(const std::string& text) {
  try {
    const auto j = nlohmann::json::parse(text);
    io::JsonReader r(j, "model.json");
    auto cfg = ensemble::read_simulation_config(r);
    r.finish();
    ensemble::validate_time_step(cfg, 0.512, "model.json");  // lightest grain d = 0.8
  } catch (const io::ConfigError& e) {
    return e.what();
  }
  return "";
}

const char* kBox = R"("box": {"lo": [0,0,0], "hi": [10,10,10]})";

}  // namespace

TEST_CASE("a valid model reads with Silbert defaults") {
  const auto j = nlohmann::json::parse(std::string("{") + kBox + "}");
  io::JsonReader r(j, "model.json");
  const auto c = ensemble::read_simulation_config(r);
  r.finish();
  CHECK(c.contact.kn == 2e5);
  CHECK(c.contact.kt == doctest::Approx(2e5 * 2 / 7));
  CHECK(c.contact.gamma_n == 50);
  CHECK(c.dt == 1e-4);
}

TEST_CASE("malformed models are rejected naming the key path") {
  struct Case {
    std::string json, expect;
  };
  const std::string b = kBox;
  const Case cases[] = {
      {"{" + b + R"(, "dtt": 1e-4})", "model.json: /dtt: unknown key"},
      {"{" + b + R"(, "dt": "small"})", "/dt: expected a number, got string"},
      {"{" + b + R"(, "dt": -1})", "/dt: must be > 0"},
      {"{" + b + R"(, "dt": 0.01})", "/dt: time step 0.01 resolves the contact time"},
      {"{" + b + R"(, "contact": {"kn": 0}})", "/contact/kn: must be > 0"},
      {"{" + b + R"(, "contact": {"law": "hooke2"}})", "/contact/law: 'hooke2' is not one of"},
      {"{" + b + R"(, "contact": {"mu": -0.1}})", "/contact/mu: must be >= 0"},
      {"{" + b + R"(, "contact": {"gama_n": 50}})", "/contact/gama_n: unknown key"},
      {R"({"box": {"lo": [0,0,0], "hi": [10,-1,10]}})", "/box/hi: hi must exceed lo"},
      {R"({"box": {"lo": [0,0], "hi": [10,10,10]}})", "/box/lo: expected 3 numbers"},
      {R"({"box": {"lo": [0,0,0], "hi": [10,10,10], "periodic": [true, 1, false]}})",
       "/box/periodic/1"},
      {"{}", "/box: required key is missing"},
      {"{" + b + R"(, "walls": [{"type": "sphere"}]})", "/walls/0/type: 'sphere' is not one of"},
      {"{" + b + R"(, "walls": [{"type": "plane"}]})",
       "/walls/0/position: required key is missing"},
      {"{" + b + R"(, "walls": [{"type": "cylinder", "radius": -2}]})",
       "/walls/0/radius: must be > 0"},
      {"{" + b + R"(, "threads": 0})", "/threads: must be >= 1"},
      {"{" + b + R"(, "gravity": [0, 0]})", "/gravity: expected 3 numbers"},
  };
  for (const auto& c : cases) {
    const std::string m = error_of(c.json);
    CHECK_MESSAGE(m.find(c.expect) != std::string::npos,
                  "input " << c.json << " gave '" << m << "'");
  }
}
