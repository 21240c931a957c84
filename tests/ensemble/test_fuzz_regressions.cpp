// The inputs kept from fuzzing (tests/data/fuzz/config/, tests/data/fuzz/state/; see
// scripts/fuzz.sh and docs/ROBUSTNESS.md), replayed through the readers the fuzz targets
// drive: each one must end in a value or an exception naming the file, never a crash.
#include <hdf5.h>

#include <algorithm>

#if defined(__SANITIZE_ADDRESS__)
#include <sanitizer/lsan_interface.h>
#define FORCELINE_LSAN 1
#endif

#include "closure/config.hpp"
#include "ensemble/checkpoint_file.hpp"
#include "ensemble/experiment.hpp"
#include "ensemble/reducers/analysis.hpp"
#include "ensemble/state_file.hpp"
#include "ensemble_support.hpp"

using namespace forceline;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> inputs(const std::string& kind) {
  std::vector<std::string> v;
  for (const auto& f :
       fs::directory_iterator(std::string(FORCELINE_SOURCE_DIR) + "/tests/data/fuzz/" + kind))
    if (f.is_regular_file() && f.path().extension() != ".md") v.push_back(f.path().string());
  std::sort(v.begin(), v.end());
  return v;
}

// libhdf5 1.10.8 loses a few free-list blocks on the error paths of some malformed files
// (tests/fuzz/lsan.supp): under LeakSanitizer, allocations made while reading a damaged
// input are not reported; that forceline closes every HDF5 object it opened is checked
// instead (H5Fget_obj_count), so a leak of ours still fails the test.
struct LibraryLeaksIgnored {
#ifdef FORCELINE_LSAN
  LibraryLeaksIgnored() {
    __lsan_disable();
  }
  ~LibraryLeaksIgnored() {
    __lsan_enable();
  }
#endif
};

}  // namespace

TEST_CASE("fuzz regression inputs: the experiment and closure readers") {
  const auto files = inputs("config");
  for (const auto& path : files) {
    INFO(path);
    // as fuzz_config: the text, parsed, then each strict reader; and from the file, as the
    // command line reads it (the message then names the file)
    const std::string text = test::read_text(path);
    try {
      (void)ensemble::read_experiment(io::parse_json(text, path), path);
    } catch (const std::exception&) {
    }
    try {
      (void)closure::parse_config(text, path);
    } catch (const std::exception&) {
    }
    try {
      (void)ensemble::read_experiment(path);
    } catch (const io::ConfigError& e) {
      CHECK(std::string(e.what()).rfind(path, 0) == 0);
    }
  }
  MESSAGE(files.size() << " inputs");
  CHECK(files.size() >= 1);
}

TEST_CASE("fuzz regression inputs: the state and checkpoint readers") {
  const auto files = inputs("state");
  for (const auto& path : files) {
    INFO(path);
    [[maybe_unused]] const LibraryLeaksIgnored ignored;
    try {
      (void)ensemble::reducers::network_from_state(ensemble::read_state(path));
    } catch (const std::exception& e) {
      CHECK(std::string(e.what()).find(path) != std::string::npos);
    }
    try {
      (void)ensemble::read_state_header(path);
    } catch (const std::exception&) {
    }
    try {
      (void)ensemble::read_checkpoint(path);
    } catch (const std::exception& e) {
      CHECK(std::string(e.what()).find(path) != std::string::npos);
    }
    CHECK(H5Fget_obj_count(static_cast<hid_t>(H5F_OBJ_ALL), H5F_OBJ_ALL) == 0);
  }
  MESSAGE(files.size() << " inputs");
  CHECK(files.size() >= 1);
}

TEST_CASE("fuzz regression inputs: what the readers say about the ones that found bugs") {
  const std::string dir = std::string(FORCELINE_SOURCE_DIR) + "/tests/data/fuzz/state/";
  struct Known {
    const char* file;
    const char* expect;
  };
  // a chunk record claiming 4 GiB: libhdf5 allocated it inside H5Dread (libFuzzer's
  // out-of-memory); now refused before the read
  // a metadata entry claiming 960 GiB: libhdf5 asks malloc for it inside H5C_protect; glibc
  // returns NULL and the library reports the failure (ASan's allocator aborted instead,
  // until the sanitizer runs were told allocator_may_return_null=1, as glibc behaves)
  // a chunk record of 99 bytes for a chunk of 15 doubles (124 bytes with the checksum):
  // libhdf5 copied 120 bytes out of the 99-byte buffer (ASan: heap-buffer-overflow in
  // H5VM_memcpyvv); now refused before the read
  const Known known[] = {
      {"checkpoint_chunk_size_4GiB.h5", "lies beyond the end of the file"},
      {"chunk_record_short.h5",
       "/particles/wx: chunk 0 is stored in 99 bytes where 120 bytes "
       "of values and a 4-byte checksum need 124"},
      {"metadata_entry_960GiB.h5", "cannot open the HDF5 file"},
  };
  for (const auto& k : known) {
    INFO(k.file);
    [[maybe_unused]] const LibraryLeaksIgnored ignored;
    std::string m;
    try {
      (void)ensemble::read_checkpoint(dir + k.file);
    } catch (const std::exception& e) {
      m = e.what();
    }
    CHECK(m.find(dir + k.file) != std::string::npos);
    CHECK(m.find(k.expect) != std::string::npos);
  }
}

TEST_CASE("a variable-length string attribute is refused before libhdf5 reads its heap") {
  // vlen_string_heap_loop.h5: a root attribute 'format' stored as a variable-length string
  // whose global heap collection has one byte changed in an object's size (written with
  // the HDF5 C API, then edited); `h5dump -A` on it does not return (libhdf5 1.10.8), as
  // fuzz_state's timeout in CI did not. forceline never writes such strings, so the reader
  // names the attribute and stops without touching the heap.
  const std::string path =
      std::string(FORCELINE_SOURCE_DIR) + "/tests/data/fuzz/state/vlen_string_heap_loop.h5";
  [[maybe_unused]] const LibraryLeaksIgnored ignored;
  for (int reader = 0; reader < 3; ++reader) {
    CAPTURE(reader);
    try {
      if (reader == 0) (void)ensemble::read_state(path);
      if (reader == 1) (void)ensemble::read_state_header(path);
      if (reader == 2) (void)ensemble::read_checkpoint(path);
      FAIL("the file was read");
    } catch (const std::exception& e) {
      const std::string what = e.what();
      CHECK(what.find(path) != std::string::npos);
      CHECK(what.find("attribute 'format' is a variable-length string") != std::string::npos);
    }
  }
  CHECK(H5Fget_obj_count(static_cast<hid_t>(H5F_OBJ_ALL), H5F_OBJ_ALL) == 0);
}
