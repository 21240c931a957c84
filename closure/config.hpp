#pragma once
// The closure's JSON experiment file (docs/CLOSURE.md lists every key), both ways: from_json
// builds the configuration, to_json writes the document that builds it again. Unknown keys,
// wrong types and out-of-range values throw io::ConfigError with the file name and the JSON
// pointer of the key, e.g. "closure.json: /drift/a: unknown key (misspelt?)".
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "closure/problem.hpp"
#include "io/json_reader.hpp"

namespace forceline::closure {

struct OutputOptions {
  bool hdf5 = true;
  bool csv = true;
  bool csv_field = false;  // the whole (z, x) field as long-format CSV (large)
};

struct ClosureConfig {
  std::string name;         // output file stem; default: the JSON file's stem
  std::string description;  // free text, copied to the outputs
  Problem problem;
  std::optional<Field> top_load;  // the surcharge at z = 0 that problem.initial evaluates
  OutputOptions output;
  std::string source_text;  // the JSON as read, stored in the HDF5 output
};

// `path` names the file in messages (its last component) and gives the default name (its
// stem). source_text is j.dump(1) and a newline: the text of a file written from j.
ClosureConfig from_json(const nlohmann::json& j, const std::string& path);
// The document from_json reads back into the same configuration (source_text aside). Keys
// at their defaults are left out, except the grid, which the pipeline's closure.json has
// always held (pipeline/closure_config.cpp). A geometry or a
// field made in code (Geometry::channel, Field::function, a z_start, an initial sigma_zz
// without top_load) has no JSON form: std::invalid_argument.
nlohmann::json to_json(const ClosureConfig& c);

// The text entry point: parses `text` (messages name `filename`'s last component), then
// from_json; source_text is `text`.
ClosureConfig parse_config(const std::string& text, const std::string& filename);
ClosureConfig load_config(const std::string& path);

}  // namespace forceline::closure
