#pragma once
// A thin RAII layer over the HDF5 C API for forceline's states and checkpoints: files,
// groups, 1-D and 2-D datasets (float64, int64, int32, uint32) written chunked with the
// Fletcher32 checksum filter, and string / number attributes. Files are written in the
// HDF5 1.8+ format, whose object headers carry metadata checksums too. Every failure is an
// h5::Error naming the file, the object and what went wrong (HDF5's own error printing is
// off; its innermost messages are appended). HDF5 stays out of this header.
#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace forceline::io::h5 {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// An open HDF5 object handle (hid_t is a 64-bit integer in HDF5 1.10); closes itself.
class Handle {
 public:
  Handle() = default;
  explicit Handle(std::int64_t id) : id_(id) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(o.id_) { o.id_ = -1; }
  Handle& operator=(Handle&& o) noexcept;
  ~Handle();
  std::int64_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset();
  std::int64_t release() {
    const std::int64_t id = id_;
    id_ = -1;
    return id;
  }

 private:
  std::int64_t id_ = -1;
};

// How a string attribute is typed: forceline's states, checkpoints and analyses hold UTF-8,
// null padded; closure.h5 keeps the ASCII, null-terminated strings it has always had.
enum class Text { utf8, ascii };

// Shape of a dataset: rank 1 (rows) or 2 (rows x cols).
struct Shape {
  int rank = 1;
  std::size_t rows = 0, cols = 1;
};

// A group (or the file's root group). Names are relative to it ("x", "sub/x").
class Group {
 public:
  Group(Handle h, std::string file, std::string path)
      : h_(std::move(h)), file_(std::move(file)), path_(std::move(path)) {}

  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }  // "/particles"
  std::string where(const std::string& name) const;  // "FILE: /particles/x"

  Group create_group(const std::string& name);
  Group group(const std::string& name) const;  // throws naming the group if missing
  bool has(const std::string& name) const;     // a link of that name exists
  void remove(const std::string& name);        // unlinks a dataset or group

  // Datasets: `cols` > 1 writes a rows x cols table (row-major, data.size() = rows*cols).
  void write(const std::string& name, const std::vector<double>& v, std::size_t cols = 1);
  void write(const std::string& name, const std::vector<std::int64_t>& v, std::size_t cols = 1);
  void write(const std::string& name, const std::vector<std::int32_t>& v, std::size_t cols = 1);
  void write(const std::string& name, const std::vector<std::uint32_t>& v, std::size_t cols = 1);
  void write(const std::string& name, const std::vector<std::uint8_t>& v, std::size_t cols = 1);

  // Reads a dataset of exactly that element type; `cols` 0 accepts rank 1 or 2, 1 demands
  // rank 1, > 1 demands a rows x cols table. Checksums are verified by HDF5 on read.
  template <class T>
  std::vector<T> read(const std::string& name, std::size_t cols = 1) const;
  Shape shape(const std::string& name) const;

  // Byte offsets in the file and sizes of a dataset's stored chunks (or of its contiguous
  // storage): for tests that corrupt payloads and for the robustness fuzzers.
  std::vector<std::pair<std::uint64_t, std::uint64_t>> storage(const std::string& name) const;

  void set_attribute(const std::string& name, const std::string& value, Text text = Text::utf8);
  void set_attribute(const std::string& name, const char* value) {
    set_attribute(name, std::string(value));
  }
  void set_attribute(const std::string& name, double value);
  void set_attribute(const std::string& name, std::int64_t value);
  void set_attribute(const std::string& name, std::uint64_t value);
  void set_attribute(const std::string& name, int value) {
    set_attribute(name, static_cast<std::int64_t>(value));
  }
  void set_attribute(const std::string& name, bool value) {
    set_attribute(name, static_cast<std::int64_t>(value ? 1 : 0));
  }
  // A string attribute of the dataset or group `object` of this group (a dataset's units).
  void set_attribute_of(const std::string& object, const std::string& name,
                        const std::string& value, Text text = Text::utf8);
  bool has_attribute(const std::string& name) const;
  void remove_attribute(const std::string& name);  // for tools and tests that edit files
  std::string string_attribute(const std::string& name) const;
  double number_attribute(const std::string& name) const;
  std::int64_t integer_attribute(const std::string& name) const;
  std::uint64_t unsigned_attribute(const std::string& name) const;

  std::int64_t id() const { return h_.get(); }

 private:
  Handle h_;
  std::string file_, path_;
};

class File {
 public:
  // Creates a file for writing. It is built in memory (HDF5's core driver) and written to
  // `path` by close() with plain checked writes: a full disk or a file size limit is then
  // an Error naming the file and the reason (ENOSPC, EFBIG), and never leaves HDF5 holding
  // a file it cannot close (libhdf5 1.10 crashes at exit on such a file).
  static File create(const std::string& path);
  // Opens an existing file (read-only unless `writable`: for tools and tests that edit
  // files); a missing, truncated or non-HDF5 file throws.
  static File open(const std::string& path, bool writable = false);

  Group& root() { return root_; }
  const Group& root() const { return root_; }
  const std::string& path() const { return path_; }
  // Flushes and closes, throwing if HDF5 cannot (the destructor closes silently, and a
  // created file that is not closed is never written). For a created file, `halfway` (a
  // test hook) is called with half of its bytes on disk.
  void close(const std::function<void()>& halfway = {});
  ~File();
  File(File&&) noexcept = default;
  File& operator=(File&&) noexcept = default;

  // The memory of a created file, handed over by HDF5 when it closes the file.
  struct Image {
    char* data = nullptr;
    std::size_t size = 0;  // bytes allocated (the file's end is in its superblock)
    ~Image();
  };

 private:
  File(Handle h, std::string path, std::unique_ptr<Image> image);
  std::unique_ptr<Image> image_;  // created files only; outlives file_ (declared first)
  Handle file_;
  std::string path_;
  Group root_;
};

// Serialises HDF5 calls across threads (the library lock is not enough for error stacks).
class Lock {
 public:
  Lock();
  ~Lock();
  Lock(const Lock&) = delete;
  Lock& operator=(const Lock&) = delete;
};

}  // namespace forceline::io::h5
