#pragma once
// Reading 1-D double datasets from an HDF5 file written by any tool: h5::File demands
// forceline's own chunked, checksummed layout, which a user's file (`forceline closure
// --compare FILE.h5`, docs/CLOSURE.md) need not have. Read-only; HDF5's own error stack is
// silenced while the file is open, so the messages are these, naming the file.
#include <string>
#include <vector>

namespace forceline::io {

class ForeignHdf5 {
 public:
  // Throws std::runtime_error "PATH: cannot open as HDF5".
  explicit ForeignHdf5(const std::string& path);
  ~ForeignHdf5();
  ForeignHdf5(const ForeignHdf5&) = delete;
  ForeignHdf5& operator=(const ForeignHdf5&) = delete;

  bool has(const std::string& name) const;  // a link of that path exists
  // Throws std::runtime_error naming the file and the dataset (missing, not 1-D, unreadable).
  std::vector<double> read_1d(const std::string& name) const;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  long long file_ = -1;  // hid_t
  void* saved_func_ = nullptr;
  void* saved_data_ = nullptr;
};

}  // namespace forceline::io
