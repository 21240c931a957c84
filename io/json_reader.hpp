#pragma once
// Strict reading of JSON configuration: every value is read through a Reader that knows
// its key path, so an error names the file and the path (e.g. "run.json: /contact/kn:
// expected a number, got string"), and finish() rejects keys nobody read (typos).
#include <nlohmann/json.hpp>

#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace forceline::io {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Nesting deeper than this is refused: copying or comparing a JSON value recurses once per
// level, and a crafted file 20000 levels deep overflows the stack (configurations need < 10).
inline constexpr int kMaxJsonDepth = 64;

// Parses JSON text; `where` (a file name) starts every message. A syntax error names the
// line and column.
nlohmann::json parse_json(const std::string& text, const std::string& where);
// The text of a JSON file as it is on disk; a folder or an unreadable file is a ConfigError.
std::string read_json_text(const std::string& path);
// Reads and parses a JSON file (parse_json, named by its path).
nlohmann::json load_json_file(const std::string& path);

// Where two documents first differ, as "/stop/max_time (replace)"; "" when equal.
std::string json_difference(const nlohmann::json& a, const nlohmann::json& b);

class JsonReader {
 public:
  JsonReader(const nlohmann::json& j, std::string file, std::string path = "")
      : j_(j), file_(std::move(file)), path_(std::move(path)) {}

  bool has(const std::string& key) const { return j_.is_object() && j_.contains(key); }
  const std::string& path() const { return path_; }
  const std::string& file() const { return file_; }
  const nlohmann::json& json() const { return j_; }

  // Which ends of a range are excluded: Open::lo reads "> lo", Open::hi "< hi".
  enum class Open { none, lo, hi, both };

  // Required and optional scalars.
  double number(const std::string& key);
  double number(const std::string& key, double fallback);
  double positive(const std::string& key);
  double positive(const std::string& key, double fallback);
  double non_negative(const std::string& key, double fallback);
  std::int64_t integer(const std::string& key);
  std::int64_t integer(const std::string& key, std::int64_t fallback);
  bool boolean(const std::string& key, bool fallback);
  std::string string(const std::string& key);
  std::string string(const std::string& key, const std::string& fallback);
  std::string choice(const std::string& key, const std::vector<std::string>& allowed);
  std::string choice(const std::string& key, const std::vector<std::string>& allowed,
                     const std::string& fallback);
  // A number in [lo, hi] (ends excluded as `open` says); else "out of range: v (expected ...)".
  double number_in(const std::string& key, double lo, double hi, Open open);
  double number_in(const std::string& key, double fallback, double lo, double hi, Open open);
  std::int64_t integer_in(const std::string& key, std::int64_t fallback, std::int64_t lo,
                          std::int64_t hi);
  // `size` numbers (0: any number of them).
  std::vector<double> numbers(const std::string& key, std::size_t size);
  std::vector<double> numbers(const std::string& key, std::size_t size,
                              std::vector<double> fallback);
  // An array of arrays of numbers, rows of any length (the caller checks the shape).
  std::vector<std::vector<double>> number_rows(const std::string& key);

  JsonReader object(const std::string& key);
  std::vector<JsonReader> array_of_objects(const std::string& key);

  // Marks a key as read (validated by hand through json()).
  void mark_read(const std::string& key) { read_.insert(key); }
  // Throws for every key of this object that was never read.
  void finish() const;
  // An error at this object's path, or at path/key.
  [[noreturn]] void fail(const std::string& message) const;
  [[noreturn]] void fail(const std::string& key, const std::string& message) const;

 private:
  const nlohmann::json& at(const std::string& key);
  std::vector<double> numbers_of(const nlohmann::json& v, const std::string& key,
                                 std::size_t size) const;
  void check_range(const std::string& key, double v, double lo, double hi, Open open) const;
  const nlohmann::json& j_;
  std::string file_, path_;
  std::set<std::string> read_;
};

}  // namespace forceline::io
