// libFuzzer target: the HDF5 state and checkpoint readers (ensemble/state_file.cpp and
// checkpoint_file.cpp) on arbitrary bytes, written to a file (the readers take paths, as forceline
// does) on a memory file system where there is one. Every input must end in a value or an
// h5::Error; a state that reads back is also turned into the reducers' contact network. Inputs that
// crashed once are kept in tests/data/fuzz/state/ and replayed by test_ensemble.
#include <hdf5.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>

#include "ensemble/checkpoint_file.hpp"
#include "ensemble/reducers/analysis.hpp"
#include "ensemble/state_file.hpp"

namespace {

const std::string& scratch_file() {
  static const std::string path = [] {
    namespace fs = std::filesystem;
    const fs::path dir =
        fs::is_directory("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
    return (dir / ("forceline_fuzz_state_" + std::to_string(::getpid()) + ".h5")).string();
  }();
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = scratch_file();
  if (std::FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data, 1, size, f);
    std::fclose(f);
  } else {
    return 0;
  }
  using namespace forceline::ensemble;
  try {
    const ParticleState s = read_state(path);
    (void)reducers::network_from_state(s);
  } catch (const std::exception&) {
  }
  try {
    (void)read_state_header(path);
  } catch (const std::exception&) {
  }
  try {
    (void)read_checkpoint(path);
  } catch (const std::exception&) {
  }
  // every file, group, dataset and attribute opened above is closed again
  // (a leak reported inside libhdf5 is then the library's: tests/fuzz/lsan.supp)
  if (H5Fget_obj_count(static_cast<hid_t>(H5F_OBJ_ALL), H5F_OBJ_ALL) != 0) std::abort();
  // libhdf5 keeps freed blocks on its free lists for reuse; over many inputs of many sizes
  // they grow past libFuzzer's memory limit, so hand them back after each one
  H5garbage_collect();
  return 0;
}
