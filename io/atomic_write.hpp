#pragma once
// Crash-safe writes: a file is written to a temporary in its own folder, fsync'ed, renamed
// over the target and the folder fsync'ed, so that a crash at any moment leaves either the
// old file or the new one, never a mixture. Failures are h5::Error (HDF5 states and
// checkpoints are the first users; one exception type for every write), and a full disk
// says how much room is left.
#include <functional>
#include <string>

namespace forceline::io {

// Writes `path` through a temporary: `fill(tmp_path)` writes the temporary, which is then
// fsync'ed and renamed over `path` (and the folder fsync'ed).
void write_atomically(const std::string& path, const std::function<void(const std::string&)>& fill);
void write_text_atomically(const std::string& path, const std::string& text);

// The crash tests' hook (FORCELINE_TEST_PAUSE_WRITE=STAGE:NAME:N, docs/ROBUSTNESS.md): a
// `fill` that writes its temporary in steps calls this with part of it on disk, and the
// process stops there when the hook names this write's "fill" stage.
void fill_pause_point(const std::string& tmp);

}  // namespace forceline::io
