#pragma once
// A realisation's folder, DIR/realisation_KKKKK/ (docs/FORMATS.md): its name, the lock that
// gives it to one process, and the tidying of what a kill may have left in it.
#include <cstdint>
#include <filesystem>
#include <string>

#include "ensemble/state_file.hpp"

namespace forceline::ensemble {

// DIR/realisation_00007
std::string realisation_dir(const std::string& out, std::int64_t k);
// k of a folder named realisation_KKKKK (digits only, at most 15), else -1.
std::int64_t realisation_index(const std::string& name);

// An exclusive flock on a lock file for the lifetime of the object: DIR/realisation_K/.lock
// (tried five times over 80 ms: `forceline status` probes it for microseconds; held longer,
// another process runs it) or DIR/.ensemble.lock (waited for: the folder's metadata is read
// and rewritten under it). The lock dies with its process.
class FileLock {
 public:
  FileLock(const std::string& path, bool wait);
  ~FileLock();
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;
  bool held() const { return held_; }

 private:
  int fd_;
  bool held_ = false;
};

// Removes the temporary files of writes cut short by a kill. In a folder other processes
// may be writing to (DIR itself, shared by shards), only those whose writer is gone:
// removing a live writer's temporary would fail its rename.
void remove_temporaries(const std::filesystem::path& dir, bool only_dead_writers);

// Writes `path` unless it exists, exclusively: a complete temporary file is hard-linked into
// place, which fails when another process got there first (atomic also on NFS, where
// O_EXCL is not). Where the file system has no hard links it falls back to a rename.
void create_text_exclusively(const std::filesystem::path& path, const std::string& text);

// A finished realisation's folder as a kill may have left it: between the state's rename
// and the removal of the checkpoint it replaces (static states keep none), before the
// state's XDMF was written, or inside that write (its temporary). All are finished here,
// under the realisation's lock (skipped if another process holds it: that one is finishing
// the folder itself).
void tidy_finished(const std::filesystem::path& dir, const std::string& state_path,
                   const ParticleState& s);

}  // namespace forceline::ensemble
