#pragma once
// The closure's JSON experiment file (docs/CLOSURE.md lists every key): one config struct,
// one factory. Unknown keys, wrong types and out-of-range values throw ConfigError with the
// file name and the JSON pointer of the key, e.g. "closure.json: /drift/a: unknown key".
#include <stdexcept>
#include <string>

#include "closure/problem.hpp"

namespace forceline::closure {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct OutputOptions {
  bool hdf5 = true;
  bool csv = true;
  bool csv_field = false;  // the whole (z, x) field as long-format CSV (large)
};

struct ClosureConfig {
  std::string name;         // output file stem; default: the JSON file's stem
  std::string description;  // free text, copied to the outputs
  Problem problem;
  OutputOptions output;
  std::string source_text;  // the JSON as read, stored in the HDF5 output
};

// filename is only used in messages (and for the default name).
ClosureConfig parse_config(const std::string& text, const std::string& filename);
ClosureConfig load_config(const std::string& path);

}  // namespace forceline::closure
