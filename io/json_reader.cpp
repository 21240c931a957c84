#include "io/json_reader.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace forceline::io {

namespace {
std::string type_name(const nlohmann::json& v) {
  if (v.is_number()) return "number";
  return v.type_name();
}
}  // namespace

std::string json_difference(const nlohmann::json& a, const nlohmann::json& b) {
  const auto d = nlohmann::json::diff(a, b);
  if (d.empty()) return "";
  const auto& op = d.front();
  return op.value("path", std::string("/")) + " (" + op.value("op", std::string("?")) + ")";
}

nlohmann::json parse_json(const std::string& text, const std::string& where) {
  const auto depth_limit = [&](int depth, nlohmann::json::parse_event_t, nlohmann::json&) {
    if (depth > kMaxJsonDepth)
      throw ConfigError(where + ": JSON nested deeper than " + std::to_string(kMaxJsonDepth) +
                        " levels");
    return true;
  };
  try {
    return nlohmann::json::parse(text, depth_limit);
  } catch (const nlohmann::json::parse_error& e) {
    // byte offset -> line and column
    std::size_t line = 1, col = 1;
    for (std::size_t k = 0; k + 1 < e.byte && k < text.size(); ++k) {
      if (text[k] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    throw ConfigError(where + ":" + std::to_string(line) + ":" + std::to_string(col) +
                      ": JSON syntax error: " + e.what());
  } catch (const nlohmann::json::exception& e) {
    // e.g. a number too large even for an integer (1e999 is an out_of_range, not a syntax
    // error, to nlohmann::json)
    throw ConfigError(where + ": not valid JSON: " + e.what());
  }
}

std::string read_json_text(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw ConfigError(path + ": is a folder, not a JSON file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open file");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

nlohmann::json load_json_file(const std::string& path) {
  return parse_json(read_json_text(path), path);
}

void JsonReader::fail(const std::string& message) const {
  throw ConfigError(file_ + ": " + (path_.empty() ? "/" : path_) + ": " + message);
}
void JsonReader::fail(const std::string& key, const std::string& message) const {
  throw ConfigError(file_ + ": " + path_ + "/" + key + ": " + message);
}

const nlohmann::json& JsonReader::at(const std::string& key) {
  if (!j_.is_object()) fail("expected an object, got " + type_name(j_));
  read_.insert(key);
  if (!j_.contains(key)) fail(key, "required key is missing");
  return j_.at(key);
}

double JsonReader::number(const std::string& key) {
  const auto& v = at(key);
  if (!v.is_number()) fail(key, "expected a number, got " + type_name(v));
  const double d = v.get<double>();
  if (!std::isfinite(d)) fail(key, "must be finite");
  return d;
}
double JsonReader::number(const std::string& key, double fallback) {
  read_.insert(key);
  return has(key) ? number(key) : fallback;
}
double JsonReader::positive(const std::string& key) {
  const double d = number(key);
  if (!(d > 0)) fail(key, "must be > 0, got " + std::to_string(d));
  return d;
}
double JsonReader::positive(const std::string& key, double fallback) {
  read_.insert(key);
  return has(key) ? positive(key) : fallback;
}
double JsonReader::non_negative(const std::string& key, double fallback) {
  read_.insert(key);
  if (!has(key)) return fallback;
  const double d = number(key);
  if (!(d >= 0)) fail(key, "must be >= 0, got " + std::to_string(d));
  return d;
}
std::int64_t JsonReader::integer(const std::string& key) {
  const auto& v = at(key);
  if (!v.is_number_integer()) fail(key, "expected an integer, got " + type_name(v));
  return v.get<std::int64_t>();
}
std::int64_t JsonReader::integer(const std::string& key, std::int64_t fallback) {
  read_.insert(key);
  return has(key) ? integer(key) : fallback;
}
bool JsonReader::boolean(const std::string& key, bool fallback) {
  read_.insert(key);
  if (!has(key)) return fallback;
  const auto& v = at(key);
  if (!v.is_boolean()) fail(key, "expected true or false, got " + type_name(v));
  return v.get<bool>();
}
std::string JsonReader::string(const std::string& key) {
  const auto& v = at(key);
  if (!v.is_string()) fail(key, "expected a string, got " + type_name(v));
  return v.get<std::string>();
}
std::string JsonReader::string(const std::string& key, const std::string& fallback) {
  read_.insert(key);
  return has(key) ? string(key) : fallback;
}
namespace {
std::string one_of(const std::string& s, const std::vector<std::string>& allowed) {
  for (const auto& a : allowed)
    if (s == a) return "";
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
  return "'" + s + "' is not one of: " + list;
}
}  // namespace

std::string JsonReader::choice(const std::string& key, const std::vector<std::string>& allowed) {
  const std::string s = string(key);
  if (const std::string bad = one_of(s, allowed); !bad.empty()) fail(key, bad);
  return s;
}
std::string JsonReader::choice(const std::string& key, const std::vector<std::string>& allowed,
                               const std::string& fallback) {
  const std::string s = string(key, fallback);
  if (const std::string bad = one_of(s, allowed); !bad.empty()) fail(key, bad);
  return s;
}
void JsonReader::check_range(const std::string& key, double v, double lo, double hi,
                             Open open) const {
  const bool open_lo = open == Open::lo || open == Open::both;
  const bool open_hi = open == Open::hi || open == Open::both;
  if ((open_lo ? v > lo : v >= lo) && (open_hi ? v < hi : v <= hi)) return;
  std::ostringstream s;
  s << "out of range: " << v << " (expected " << (open_lo ? "> " : ">= ") << lo;
  if (std::isfinite(hi)) s << " and " << (open_hi ? "< " : "<= ") << hi;
  s << ")";
  fail(key, s.str());
}
double JsonReader::number_in(const std::string& key, double lo, double hi, Open open) {
  const double d = number(key);
  check_range(key, d, lo, hi, open);
  return d;
}
double JsonReader::number_in(const std::string& key, double fallback, double lo, double hi,
                             Open open) {
  read_.insert(key);
  return has(key) ? number_in(key, lo, hi, open) : fallback;
}
std::int64_t JsonReader::integer_in(const std::string& key, std::int64_t fallback, std::int64_t lo,
                                    std::int64_t hi) {
  read_.insert(key);
  if (!has(key)) return fallback;
  const std::int64_t i = integer(key);
  if (i < lo || i > hi)
    fail(key, "out of range: " + std::to_string(i) + " (expected " + std::to_string(lo) + " to " +
                  std::to_string(hi) + ")");
  return i;
}
std::vector<double> JsonReader::numbers_of(const nlohmann::json& v, const std::string& key,
                                           std::size_t size) const {
  const std::string count = size ? std::to_string(size) + " numbers" : "numbers";
  if (!v.is_array()) fail(key, "expected an array of " + count + ", got " + type_name(v));
  if (size && v.size() != size)
    fail(key, "expected " + count + ", got " + std::to_string(v.size()));
  std::vector<double> out;
  for (std::size_t k = 0; k < v.size(); ++k) {
    if (!v[k].is_number())
      fail(key + "/" + std::to_string(k), "expected a number, got " + type_name(v[k]));
    out.push_back(v[k].get<double>());
    if (!std::isfinite(out.back())) fail(key + "/" + std::to_string(k), "must be finite");
  }
  return out;
}
std::vector<double> JsonReader::numbers(const std::string& key, std::size_t size) {
  return numbers_of(at(key), key, size);
}
std::vector<double> JsonReader::numbers(const std::string& key, std::size_t size,
                                        std::vector<double> fallback) {
  read_.insert(key);
  return has(key) ? numbers(key, size) : fallback;
}
std::vector<std::vector<double>> JsonReader::number_rows(const std::string& key) {
  const auto& v = at(key);
  if (!v.is_array()) fail(key, "expected an array of arrays of numbers, got " + type_name(v));
  std::vector<std::vector<double>> rows;
  for (std::size_t k = 0; k < v.size(); ++k)
    rows.push_back(numbers_of(v[k], key + "/" + std::to_string(k), 0));
  return rows;
}
JsonReader JsonReader::object(const std::string& key) {
  const auto& v = at(key);
  if (!v.is_object()) fail(key, "expected an object, got " + type_name(v));
  return JsonReader(v, file_, path_ + "/" + key);
}
std::vector<JsonReader> JsonReader::array_of_objects(const std::string& key) {
  const auto& v = at(key);
  if (!v.is_array()) fail(key, "expected an array, got " + type_name(v));
  std::vector<JsonReader> out;
  for (std::size_t k = 0; k < v.size(); ++k) {
    if (!v[k].is_object())
      fail(key + "/" + std::to_string(k), "expected an object, got " + type_name(v[k]));
    out.emplace_back(v[k], file_, path_ + "/" + key + "/" + std::to_string(k));
  }
  return out;
}
void JsonReader::finish() const {
  if (!j_.is_object()) return;
  for (auto it = j_.begin(); it != j_.end(); ++it)
    if (!read_.count(it.key())) fail(it.key(), "unknown key (misspelt?)");
}

}  // namespace forceline::io
