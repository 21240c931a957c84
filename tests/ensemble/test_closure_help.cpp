// `forceline closure --help` names every key of CLOSURE.json that docs/CLOSURE.md's table
// lists (the manual keeps the types, defaults and units; the help is the short list).
#include <doctest/doctest.h>

#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include "ensemble/ensemble_support.hpp"

using namespace forceline::test;

namespace {

// The keys in the first column of the table under "## CLOSURE.json", last component only
// ("geometry.wall_alpha" -> "wall_alpha"; "`x_min`, `x_max`" gives both).
std::set<std::string> manual_keys() {
  std::ifstream in(std::string(FORCELINE_SOURCE_DIR) + "/docs/CLOSURE.md");
  std::set<std::string> keys;
  std::string line;
  bool section = false;
  const std::regex key("`([a-z_.]+)`");
  while (std::getline(in, line)) {
    if (line.rfind("## ", 0) == 0) section = line == "## CLOSURE.json";
    if (!section || line.rfind("| `", 0) != 0) continue;
    const std::string first = line.substr(0, line.find('|', 1));
    for (std::sregex_iterator m(first.begin(), first.end(), key), e; m != e; ++m) {
      const std::string k = (*m)[1];
      keys.insert(k.substr(k.rfind('.') + 1));
    }
  }
  return keys;
}

}  // namespace

TEST_CASE("closure --help names every key of the manual's CLOSURE.json table") {
  const std::string log = scratch("closure_help") + "/help.txt";
  REQUIRE(run_forceline({"closure", "--help"}, log) == 0);
  std::ifstream f(log);
  std::stringstream s;
  s << f.rdbuf();
  const std::string help = s.str();
  const auto keys = manual_keys();
  CHECK(keys.size() >= 25);  // the table's rows (26 keys): a parse that found few is a bug
  for (const auto& k : keys) {
    CAPTURE(k);
    CHECK(std::regex_search(help, std::regex("\\b" + k + "\\b")));
  }
}
