#include "io/atomic_write.hpp"

#include <fcntl.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "io/hdf5_file.hpp"

namespace forceline::io {

namespace fs = std::filesystem;

namespace {

// FORCELINE_TEST_PAUSE_WRITE=STAGE:NAME:N stops this process inside its N-th atomic write of
// a file called NAME, so that a test can SIGKILL it there (docs/ROBUSTNESS.md). STAGE is
// "fill" (the temporary file half written: some datasets flushed to disk, the rest not),
// "rename" (the temporary complete and synced, not yet renamed) or "renamed" (renamed, the
// folder not yet synced). The process prints one line to stderr and sleeps until killed.
struct PauseHook {
  std::string stage, name;
  long n = 0;
  std::atomic<long> seen{0};
};

PauseHook* pause_hook() {
  static PauseHook* hook = []() -> PauseHook* {
    const char* v = std::getenv("FORCELINE_TEST_PAUSE_WRITE");
    if (!v || !*v) return nullptr;
    const std::string s = v;
    const auto a = s.find(':'), b = s.rfind(':');
    auto* h = new PauseHook;  // lives as long as the process
    if (a != std::string::npos && b > a) {
      h->stage = s.substr(0, a);
      h->name = s.substr(a + 1, b - a - 1);
      h->n = std::atol(s.c_str() + b + 1);
    }
    if (h->n < 1 || (h->stage != "fill" && h->stage != "rename" && h->stage != "renamed"))
      throw std::invalid_argument("FORCELINE_TEST_PAUSE_WRITE='" + s +
                                  "': expected STAGE:NAME:N with STAGE fill, rename or renamed");
    return h;
  }();
  return hook;
}

// The stage at which the write in progress on this thread pauses ("" for none).
thread_local std::string t_pause_stage;

void pause_point(const char* stage, const std::string& file) {
  if (t_pause_stage != stage) return;
  std::fprintf(stderr, "forceline: test pause at '%s' while writing %s (pid %d)\n", stage,
               file.c_str(), static_cast<int>(::getpid()));
  std::fflush(stderr);
  for (;;) ::pause();
}

void fsync_path(const std::string& path, bool directory) {
  const int fd = ::open(path.c_str(), directory ? O_RDONLY | O_DIRECTORY : O_RDONLY);
  if (fd < 0) throw h5::Error(path + ": cannot open for fsync: " + std::strerror(errno));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) throw h5::Error(path + ": fsync failed: " + std::strerror(err));
}

}  // namespace

void fill_pause_point(const std::string& tmp) {
  pause_point("fill", tmp);
}

void write_atomically(const std::string& path,
                      const std::function<void(const std::string&)>& fill) {
  static std::atomic<unsigned> counter{0};
  const fs::path p(path);
  const fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
  const fs::path tmp = dir / ("." + p.filename().string() + ".tmp." + std::to_string(::getpid()) +
                              "." + std::to_string(counter++));
  PauseHook* hook = pause_hook();
  t_pause_stage = hook && p.filename() == hook->name && ++hook->seen == hook->n ? hook->stage : "";
  try {
    fill(tmp.string());
    fsync_path(tmp.string(), false);
    pause_point("rename", tmp.string());
    std::error_code ec;
    fs::rename(tmp, p, ec);
    if (ec)
      throw h5::Error(path + ": cannot rename the temporary file into place: " + ec.message());
    pause_point("renamed", path);
    fsync_path(dir.string(), true);
  } catch (const std::exception& e) {
    std::error_code ec;
    fs::remove(tmp, ec);
    // a full disk (ENOSPC) or a file size limit (EFBIG): say how much room is left there
    struct statvfs fsinfo {};
    if (::statvfs(dir.c_str(), &fsinfo) != 0) throw;
    const auto free_bytes = static_cast<unsigned long long>(fsinfo.f_bavail) * fsinfo.f_frsize;
    throw h5::Error(std::string(e.what()) + " [" + std::to_string(free_bytes) +
                    " bytes free on its file system; the previous " + p.filename().string() +
                    ", if any, is untouched]");
  }
}

void write_text_atomically(const std::string& path, const std::string& text) {
  write_atomically(path, [&](const std::string& tmp) {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f << text;
    f.close();
    if (!f) throw h5::Error(tmp + ": cannot write: " + std::strerror(errno));
  });
}

}  // namespace forceline::io
