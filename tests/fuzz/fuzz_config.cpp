// libFuzzer target: the JSON configuration readers, experiment (ensemble/experiment.cpp)
// and closure (closure/config.cpp), on arbitrary bytes. Every input must end in a value or a
// ConfigError (a std::exception); anything else (a crash, a sanitizer report, a hang) is a
// bug. Inputs that crashed once are kept in tests/data/fuzz/config/ and replayed by
// test_ensemble ("fuzz regression inputs").
#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>

#include "closure/config.hpp"
#include "ensemble/experiment.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    // read_experiment(path) minus the file read: parse, then the strict reader
    (void)forceline::ensemble::read_experiment(forceline::io::parse_json(text, "fuzz.json"),
                                               "fuzz.json");
  } catch (const std::exception&) {
  }
  try {
    (void)forceline::closure::parse_config(text, "fuzz.json");
  } catch (const std::exception&) {
  }
  return 0;
}
