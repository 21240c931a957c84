#pragma once
// Fingerprints of a stage's inputs and the record of them (DIR/pipeline.json): a stage is
// skipped when the fingerprint of its inputs matches the one recorded when it last ran and
// its outputs are all there.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace forceline::pipeline {

// FNV-1a, 64 bits, continuing from `h`.
std::uint64_t fnv1a(const std::string& s, std::uint64_t h = 1469598103934665603ull);
std::string hex(std::uint64_t h);  // 16 hex digits

// Name (relative to DIR, so that DIR may be named either way or moved), size and
// modification time of each file: a file rewritten (a realisation redone, an analysis with
// other settings) changes it.
std::string files_fingerprint(const std::vector<std::string>& paths,
                              const std::filesystem::path& dir);

std::string text_of(const std::string& path);  // the whole file; "" when unreadable

double seconds_since(std::chrono::steady_clock::time_point t0);

class Stamps {
 public:
  explicit Stamps(const std::string& dir);  // reads DIR/pipeline.json (unreadable: none)
  bool matches(const std::string& stage, const std::string& fingerprint,
               const std::vector<std::string>& outputs) const;
  void record(const std::string& stage, const std::string& fingerprint, double seconds);

 private:
  std::string path_;
  nlohmann::json j_ = nlohmann::json::object();
};

}  // namespace forceline::pipeline
