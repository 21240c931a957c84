// forceline::io's JSON reader on its own: ranges, choices, rows and messages (file and key
// path first), and the text of a file as on disk (written atomically).
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "io/atomic_write.hpp"
#include "io/json_reader.hpp"

using namespace forceline;
using Open = io::JsonReader::Open;

namespace {

// The message of what `read` throws for `text` ("" if nothing).
template <class F>
std::string error_of(const std::string& text, F read) {
  const nlohmann::json j = io::parse_json(text, "t.json");
  io::JsonReader r(j, "t.json");
  try {
    read(r);
  } catch (const io::ConfigError& e) {
    return e.what();
  }
  return "";
}

std::string scratch(const std::string& name) {
  const auto dir = std::filesystem::path(FORCELINE_BINARY_DIR) / "test_scratch" / "io";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

}  // namespace

TEST_CASE("JSON reader: ranges name the key and the bounds") {
  constexpr double inf = std::numeric_limits<double>::infinity();
  const auto angle = [](io::JsonReader& r) { r.number_in("a", 0, 90, Open::both); };
  CHECK(error_of(R"({"a": 90})", angle) == "t.json: /a: out of range: 90 (expected > 0 and < 90)");
  CHECK(error_of(R"({"a": 45})", angle).empty());
  CHECK(error_of(R"({"a": 0})", [](io::JsonReader& r) {
          r.number_in("a", 0, inf, Open::none);
        }).empty());
  CHECK(error_of(R"({"a": -1})", [](io::JsonReader& r) { r.number_in("a", 0, inf, Open::lo); }) ==
        "t.json: /a: out of range: -1 (expected > 0)");
  CHECK(error_of(R"({})", [](io::JsonReader& r) {
          CHECK(r.number_in("a", 7.5, 0, 1, Open::none) == 7.5);  // a fallback is not checked
          CHECK(r.integer_in("n", 4, 5, 6) == 4);
        }).empty());
  CHECK(error_of(R"({"n": 2})", [](io::JsonReader& r) { r.integer_in("n", 4, 3, 10); }) ==
        "t.json: /n: out of range: 2 (expected 3 to 10)");
  CHECK(error_of(R"({"n": 2.5})", [](io::JsonReader& r) { r.integer_in("n", 4, 3, 10); }) ==
        "t.json: /n: expected an integer, got number");
}

TEST_CASE("JSON reader: choices, numbers and rows of numbers") {
  CHECK(error_of(R"({})", [](io::JsonReader& r) {
          r.choice("k", {"a", "b"});
        }) == "t.json: /k: required key is missing");
  CHECK(error_of(R"({"k": "c"})", [](io::JsonReader& r) {
          r.choice("k", {"a", "b"});
        }) == "t.json: /k: 'c' is not one of: a, b");
  CHECK(error_of(R"({"v": 3})", [](io::JsonReader& r) { r.numbers("v", 0); }) ==
        "t.json: /v: expected an array of numbers, got number");
  CHECK(error_of(R"({"v": [1]})", [](io::JsonReader& r) { r.numbers("v", 2); }) ==
        "t.json: /v: expected 2 numbers, got 1");
  CHECK(error_of(R"({"o": {"v": [[1, 2], [3, "x"]]}})", [](io::JsonReader& r) {
          r.object("o").number_rows("v");
        }) == "t.json: /o/v/1/1: expected a number, got string");
  CHECK(error_of(R"({"v": [[1, 2], [3]], "w": 1})", [](io::JsonReader& r) {
          CHECK(r.number_rows("v") == std::vector<std::vector<double>>{{1, 2}, {3}});
          r.finish();
        }) == "t.json: /w: unknown key (misspelt?)");
}

TEST_CASE("JSON files: the text as on disk, a missing file and a syntax error named") {
  const std::string path = scratch("a.json");
  io::write_text_atomically(path, "{\"a\": [1,\n 2}\n");
  CHECK(io::read_json_text(path) == "{\"a\": [1,\n 2}\n");
  try {
    (void)io::load_json_file(path);
    FAIL("no error");
  } catch (const io::ConfigError& e) {
    CHECK(std::string(e.what()).rfind(path + ":2:3: JSON syntax error", 0) == 0);
  }
  CHECK_THROWS_WITH_AS(io::read_json_text(path + ".missing"),
                       (path + ".missing: cannot open file").c_str(), io::ConfigError);
  for (const auto& e :
       std::filesystem::directory_iterator(std::filesystem::path(path).parent_path()))
    CHECK(e.path().filename().string().find(".tmp.") == std::string::npos);
}
