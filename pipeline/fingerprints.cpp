#include "pipeline/fingerprints.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "ensemble/state_file.hpp"
#include "io/atomic_write.hpp"

namespace forceline::pipeline {

namespace fs = std::filesystem;
using nlohmann::json;

std::uint64_t fnv1a(const std::string& s, std::uint64_t h) {
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

std::string hex(std::uint64_t h) {
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
  return b;
}

std::string files_fingerprint(const std::vector<std::string>& paths, const fs::path& dir) {
  std::uint64_t h = fnv1a("files");
  for (const auto& p : paths) {
    std::error_code ec;
    const auto size = fs::file_size(p, ec);
    const auto mtime = fs::last_write_time(p, ec).time_since_epoch().count();
    const std::string name = fs::path(p).lexically_relative(dir).generic_string();
    h = fnv1a(name + "|" + std::to_string(ec ? 0 : size) + "|" + std::to_string(mtime), h);
  }
  return hex(h);
}

std::string text_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

Stamps::Stamps(const std::string& dir) : path_((fs::path(dir) / "pipeline.json").string()) {
  if (!fs::exists(path_)) return;
  try {
    j_ = json::parse(text_of(path_));
  } catch (const std::exception&) {
    std::fprintf(stderr, "pipeline: %s unreadable, every stage runs again\n", path_.c_str());
    j_ = json::object();
  }
}

bool Stamps::matches(const std::string& stage, const std::string& fingerprint,
                     const std::vector<std::string>& outputs) const {
  if (!j_.contains(stage) || j_[stage].value("inputs", "") != fingerprint) return false;
  return std::all_of(outputs.begin(), outputs.end(),
                     [](const std::string& o) { return fs::exists(o); });
}

void Stamps::record(const std::string& stage, const std::string& fingerprint, double seconds) {
  j_[stage] = {{"inputs", fingerprint}, {"seconds", seconds}};
  io::write_text_atomically(path_, j_.dump(1) + "\n");
}

}  // namespace forceline::pipeline
