#include "ensemble/realisation_folder.hpp"
#include "io/atomic_write.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <thread>

namespace forceline::ensemble {

namespace fs = std::filesystem;

namespace {

// A temporary file of a write (".NAME.tmp.PID.N", io::write_atomically) by its name.
bool is_temporary(const std::string& name) {
  return name.size() > 1 && name[0] == '.' && name.find(".tmp.") != std::string::npos;
}

bool has_temporaries(const fs::path& dir) {
  std::error_code ec;
  for (const auto& f : fs::directory_iterator(dir, ec))
    if (is_temporary(f.path().filename().string())) return true;
  return false;
}

}  // namespace

std::string realisation_dir(const std::string& out, std::int64_t k) {
  char name[40];
  std::snprintf(name, sizeof name, "realisation_%05lld", static_cast<long long>(k));
  return (fs::path(out) / name).string();
}

std::int64_t realisation_index(const std::string& name) {
  const std::string prefix = "realisation_";
  if (name.rfind(prefix, 0) != 0 || name.size() == prefix.size() ||
      name.size() > prefix.size() + 15)
    return -1;
  const std::string digits = name.substr(prefix.size());
  if (!std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return -1;
  return std::stoll(digits);
}

FileLock::FileLock(const std::string& path, bool wait)
    : fd_(::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644)) {
  if (fd_ < 0) return;
  if (wait) {
    held_ = ::flock(fd_, LOCK_EX) == 0;
    return;
  }
  for (int attempt = 0; attempt < 5 && !held_; ++attempt) {
    if (attempt > 0) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    held_ = ::flock(fd_, LOCK_EX | LOCK_NB) == 0;
  }
}

FileLock::~FileLock() {
  if (fd_ >= 0) ::close(fd_);
}

void remove_temporaries(const fs::path& dir, bool only_dead_writers) {
  std::error_code ec;
  for (const auto& f : fs::directory_iterator(dir, ec)) {
    const std::string name = f.path().filename().string();
    if (!is_temporary(name)) continue;
    const auto at = name.find(".tmp.");
    if (only_dead_writers) {
      const long pid = std::atol(name.c_str() + at + 5);
      if (pid <= 0 || pid == static_cast<long>(::getpid()) ||
          !(::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH))
        continue;
    }
    fs::remove(f.path(), ec);
  }
}

void create_text_exclusively(const fs::path& path, const std::string& text) {
  std::string name = ".";  // appended, not "." + ...: GCC 12 warns falsely (-Wrestrict) there
  name += path.filename().string() + ".new." + std::to_string(::getpid());
  const fs::path tmp = path.parent_path() / name;
  io::write_text_atomically(tmp.string(), text);
  if (::link(tmp.c_str(), path.c_str()) != 0 && errno != EEXIST && !fs::exists(path)) {
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) throw std::runtime_error(path.string() + ": cannot create: " + ec.message());
  }
  std::error_code ec;
  fs::remove(tmp, ec);
}

void tidy_finished(const fs::path& dir, const std::string& state_path, const ParticleState& s) {
  const fs::path ckpt = dir / "checkpoint.h5", xdmf = dir / "state.xdmf";
  const bool stale_checkpoint = s.is_static && fs::exists(ckpt);
  if (!stale_checkpoint && fs::exists(xdmf) && !has_temporaries(dir)) return;
  const FileLock lock((dir / ".lock").string(), false);
  if (!lock.held()) return;
  remove_temporaries(dir, false);  // this process holds the folder's lock
  std::error_code ec;
  if (stale_checkpoint) fs::remove(ckpt, ec);
  if (!fs::exists(xdmf)) write_xdmf(xdmf.string(), state_path, s);
}

}  // namespace forceline::ensemble
