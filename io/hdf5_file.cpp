#include "io/hdf5_file.hpp"

#include <fcntl.h>
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <type_traits>
#include <utility>

namespace forceline::io::h5 {

static_assert(std::is_same_v<hid_t, std::int64_t>, "HDF5 >= 1.10 with 64-bit hid_t expected");

namespace {

// Chunks of about 256 KiB: large enough for fast I/O, small enough that a flipped byte is
// pinned to a small part of a dataset.
constexpr std::size_t kChunkBytes = 256 * 1024;

// HDF5 prints its error stack by default; forceline reports errors itself. The setting is
// per thread in a thread-safe build.
void quiet() {
  thread_local bool done = false;
  if (!done) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    done = true;
  }
}

herr_t collect(unsigned, const H5E_error2_t* e, void* data) {
  auto* v = static_cast<std::vector<std::string>*>(data);
  if (e->desc && *e->desc) {
    std::string d = e->desc;
    if (std::find(v->begin(), v->end(), d) == v->end()) v->push_back(std::move(d));
  }
  return 0;
}

// The innermost messages of HDF5's error stack ("truncated file", "Fletcher32 checksum
// failure", ...), the most specific last.
std::string hdf5_reason() {
  std::vector<std::string> msgs;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, collect, &msgs);
  H5Eclear2(H5E_DEFAULT);
  if (msgs.empty()) return "";
  const std::size_t keep = std::min<std::size_t>(msgs.size(), 3);
  std::string s = " (HDF5: ";
  for (std::size_t k = 0; k < keep; ++k) s += (k ? "; " : "") + msgs[k];
  return s + ")";
}

[[noreturn]] void fail(const std::string& where, const std::string& what) {
  throw Error(where + ": " + what + hdf5_reason());
}

std::string join(const std::string& path, const std::string& name) {
  return path == "/" ? "/" + name : path + "/" + name;
}

std::recursive_mutex& mutex() {
  static std::recursive_mutex m;
  return m;
}

template <class T>
struct TypeOf;
template <>
struct TypeOf<double> {
  static hid_t mem() { return H5T_NATIVE_DOUBLE; }
  static hid_t file() { return H5T_IEEE_F64LE; }
  static constexpr H5T_class_t cls = H5T_FLOAT;
  static constexpr bool is_signed = true;
  static constexpr const char* name = "float64";
};
template <>
struct TypeOf<std::int64_t> {
  static hid_t mem() { return H5T_NATIVE_INT64; }
  static hid_t file() { return H5T_STD_I64LE; }
  static constexpr H5T_class_t cls = H5T_INTEGER;
  static constexpr bool is_signed = true;
  static constexpr const char* name = "int64";
};
template <>
struct TypeOf<std::int32_t> {
  static hid_t mem() { return H5T_NATIVE_INT32; }
  static hid_t file() { return H5T_STD_I32LE; }
  static constexpr H5T_class_t cls = H5T_INTEGER;
  static constexpr bool is_signed = true;
  static constexpr const char* name = "int32";
};
template <>
struct TypeOf<std::uint32_t> {
  static hid_t mem() { return H5T_NATIVE_UINT32; }
  static hid_t file() { return H5T_STD_U32LE; }
  static constexpr H5T_class_t cls = H5T_INTEGER;
  static constexpr bool is_signed = false;
  static constexpr const char* name = "uint32";
};
template <>
struct TypeOf<std::uint8_t> {
  static hid_t mem() { return H5T_NATIVE_UINT8; }
  static hid_t file() { return H5T_STD_U8LE; }
  static constexpr H5T_class_t cls = H5T_INTEGER;
  static constexpr bool is_signed = false;
  static constexpr const char* name = "uint8";
};

template <>
struct TypeOf<std::uint64_t> {
  static hid_t mem() { return H5T_NATIVE_UINT64; }
  static hid_t file() { return H5T_STD_U64LE; }
};

template <class T>
void write_dataset(hid_t loc, const std::string& where, const std::string& name,
                   const std::vector<T>& v, std::size_t cols) {
  quiet();
  if (cols == 0 || v.size() % cols != 0)
    throw Error(where + ": " + std::to_string(v.size()) + " values do not fill rows of " +
                std::to_string(cols));
  const hsize_t rows = v.size() / cols;
  const int rank = cols > 1 ? 2 : 1;
  const hsize_t dims[2] = {rows, cols};
  Handle space(H5Screate_simple(rank, dims, nullptr));
  if (!space.valid()) fail(where, "cannot create a dataspace");
  Handle dcpl(H5Pcreate(H5P_DATASET_CREATE));
  if (rows > 0) {
    // chunked with Fletcher32: a flipped payload byte fails the read
    const hsize_t per_row = cols * sizeof(T);
    const hsize_t chunk_rows = std::max<hsize_t>(1, std::min<hsize_t>(rows, kChunkBytes / per_row));
    const hsize_t chunk[2] = {chunk_rows, cols};
    if (H5Pset_chunk(dcpl.get(), rank, chunk) < 0 || H5Pset_fletcher32(dcpl.get()) < 0)
      fail(where, "cannot set chunking and the Fletcher32 filter");
  }
  Handle set(H5Dcreate2(loc, name.c_str(), TypeOf<T>::file(), space.get(), H5P_DEFAULT, dcpl.get(),
                        H5P_DEFAULT));
  if (!set.valid()) fail(where, "cannot create the dataset");
  if (rows > 0 &&
      H5Dwrite(set.get(), TypeOf<T>::mem(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
    fail(where, "cannot write the dataset");
}

Handle open_dataset(hid_t loc, const std::string& where, const std::string& name) {
  quiet();
  const htri_t e = H5Lexists(loc, name.c_str(), H5P_DEFAULT);
  if (e < 0) fail(where, "cannot look the dataset up (damaged group metadata)");
  if (e == 0) throw Error(where + ": missing dataset");
  Handle set(H5Dopen2(loc, name.c_str(), H5P_DEFAULT));
  if (!set.valid()) fail(where, "cannot open the dataset (not a dataset, or a corrupt header)");
  return set;
}

Shape shape_of(hid_t set, const std::string& where) {
  Handle space(H5Dget_space(set));
  if (!space.valid()) fail(where, "cannot read the dataspace");
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 1 || rank > 2)
    throw Error(where + ": expected a 1-D or 2-D dataset, found rank " + std::to_string(rank));
  hsize_t dims[2] = {0, 1};
  if (H5Sget_simple_extent_dims(space.get(), dims, nullptr) < 0)
    fail(where, "cannot read the dimensions");
  Shape s;
  s.rank = rank;
  s.rows = dims[0];
  s.cols = rank == 2 ? dims[1] : 1;
  return s;
}

// Where a dataset's bytes are stored: its chunks (file offset, stored size, filter mask:
// a set bit is a filter skipped for that chunk), or its contiguous block (mask 0).
struct Stored {
  std::uint64_t offset = 0, size = 0;
  unsigned filter_mask = 0;
};

std::vector<Stored> stored_parts(hid_t set, const std::string& where) {
  std::vector<Stored> out;
  Handle dcpl(H5Dget_create_plist(set));
  if (H5Pget_layout(dcpl.get()) == H5D_CHUNKED) {
    Handle space(H5Dget_space(set));
    hsize_t n = 0;
    if (H5Dget_num_chunks(set, space.get(), &n) < 0) fail(where, "cannot list chunks");
    for (hsize_t k = 0; k < n; ++k) {
      hsize_t offset[2] = {0, 0};
      Stored c;
      haddr_t addr = 0;
      hsize_t size = 0;
      if (H5Dget_chunk_info(set, space.get(), k, offset, &c.filter_mask, &addr, &size) < 0)
        fail(where, "cannot locate chunk " + std::to_string(k));
      c.offset = addr;
      c.size = size;
      out.push_back(c);
    }
  } else {
    const haddr_t addr = H5Dget_offset(set);
    if (addr != HADDR_UNDEF) out.push_back({addr, H5Dget_storage_size(set), 0});
    H5Eclear2(H5E_DEFAULT);
  }
  return out;
}

// The bytes of one chunk of a dataset forceline wrote (chunked, Fletcher32 the only filter),
// from its creation properties; an Error names any other layout or filter.
std::uint64_t checked_chunk_bytes(hid_t set, const std::string& where, int rank,
                                  std::size_t element) {
  Handle dcpl(H5Dget_create_plist(set));
  if (!dcpl.valid()) fail(where, "cannot read the creation properties");
  const std::string foreign =
      " (forceline stores data in chunks with a Fletcher32 checksum: a damaged or foreign file)";
  if (H5Pget_layout(dcpl.get()) != H5D_CHUNKED) throw Error(where + ": not chunked" + foreign);
  unsigned flags = 0;
  std::size_t nvalues = 0;
  if (H5Pget_nfilters(dcpl.get()) != 1 ||
      H5Pget_filter2(dcpl.get(), 0, &flags, &nvalues, nullptr, 0, nullptr, nullptr) !=
          H5Z_FILTER_FLETCHER32)
    throw Error(where + ": filters other than the one Fletcher32 checksum" + foreign);
  hsize_t dims[2] = {0, 0};
  if (H5Pget_chunk(dcpl.get(), 2, dims) != rank)
    throw Error(where + ": a chunk of another rank" + foreign);
  double bytes = static_cast<double>(element);
  for (int d = 0; d < rank; ++d) bytes *= static_cast<double>(dims[d]);
  if (bytes < 1 || bytes > 4.0 * 1024 * 1024 * 1024)
    throw Error(where + ": a chunk of implausible size" + foreign);
  return static_cast<std::uint64_t>(bytes);
}

template <class T>
std::vector<T> read_dataset(hid_t loc, const std::string& where, const std::string& name,
                            std::size_t cols) {
  Handle set = open_dataset(loc, where, name);
  Handle type(H5Dget_type(set.get()));
  if (!type.valid()) fail(where, "cannot read the element type");
  const H5T_class_t cls = H5Tget_class(type.get());
  const bool sign_ok =
      cls != H5T_INTEGER || (H5Tget_sign(type.get()) == H5T_SGN_2) == TypeOf<T>::is_signed;
  if (cls != TypeOf<T>::cls || H5Tget_size(type.get()) != sizeof(T) || !sign_ok)
    throw Error(where + ": expected " + TypeOf<T>::name + " elements");
  const Shape s = shape_of(set.get(), where);
  if (cols == 1 && s.rank != 1)
    throw Error(where + ": expected a 1-D dataset, found " + std::to_string(s.rows) + " x " +
                std::to_string(s.cols));
  if (cols > 1 && (s.rank != 2 || s.cols != cols))
    throw Error(where + ": expected " + std::to_string(cols) + " columns, found shape " +
                std::to_string(s.rows) + " x " + std::to_string(s.cols));
  // guard against absurd sizes from a damaged or foreign header before allocating:
  // forceline never compresses, so the values must fit in the file
  const hsize_t storage = H5Dget_storage_size(set.get());
  const double bytes = static_cast<double>(s.rows) * static_cast<double>(s.cols) * sizeof(T);
  hsize_t file_bytes = 0;
  {
    Handle file(H5Iget_file_id(set.get()));
    if (!file.valid() || H5Fget_filesize(file.get(), &file_bytes) < 0)
      fail(where, "cannot read the file size");
  }
  if (bytes > static_cast<double>(file_bytes) || bytes > 64.0 * 1024 * 1024 * 1024)
    throw Error(where + ": implausible size " + std::to_string(s.rows) + " x " +
                std::to_string(s.cols) + " for a file of " + std::to_string(file_bytes) + " bytes");
  std::vector<T> v(s.rows * s.cols);
  if (!v.empty()) {
    if (storage == 0) throw Error(where + ": the dataset has no stored data");
    // forceline stores every non-empty dataset in chunks with a Fletcher32 checksum and no
    // other filter (write_dataset); anything else is not its data or has a damaged header
    // and would reach H5Dread unchecked
    const std::uint64_t chunk_bytes = checked_chunk_bytes(set.get(), where, s.rank, sizeof(T));
    // a damaged chunk record must not reach H5Dread: libhdf5 allocates what it says
    // (fuzzing found 4 GiB), and a chunk with its filters skipped bypasses the checksum
    const auto parts = stored_parts(set.get(), where);
    for (std::size_t k = 0; k < parts.size(); ++k) {
      if (parts[k].offset > file_bytes || parts[k].size > file_bytes - parts[k].offset)
        throw Error(where + ": chunk " + std::to_string(k) + " (" + std::to_string(parts[k].size) +
                    " bytes at " + std::to_string(parts[k].offset) +
                    ") lies beyond the end of the file (" + std::to_string(file_bytes) +
                    " bytes): a damaged chunk index");
      // libhdf5 1.10.8 copies a whole chunk out of what the filter returned without
      // comparing the two sizes (fuzzing: a chunk record of 99 bytes for 15 doubles, read
      // 21 bytes past the buffer): a stored chunk is its values and the 4 checksum bytes
      if (parts[k].size != chunk_bytes + 4)
        throw Error(where + ": chunk " + std::to_string(k) + " is stored in " +
                    std::to_string(parts[k].size) + " bytes where " + std::to_string(chunk_bytes) +
                    " bytes of values and a 4-byte checksum need " +
                    std::to_string(chunk_bytes + 4) + " (a damaged chunk record)");
      if (parts[k].filter_mask != 0)
        throw Error(where + ": chunk " + std::to_string(k) +
                    " is stored without its Fletcher32 checksum (a damaged chunk record)");
    }
    if (H5Dread(set.get(), TypeOf<T>::mem(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
      fail(where, "cannot read the data (checksum mismatch or damaged file)");
  }
  return v;
}

Handle open_attribute(hid_t obj, const std::string& where, const std::string& name) {
  quiet();
  const htri_t e = H5Aexists(obj, name.c_str());
  if (e < 0) fail(where, "cannot read attribute '" + name + "' (damaged object header)");
  if (e == 0) throw Error(where + ": missing attribute '" + name + "'");
  Handle a(H5Aopen(obj, name.c_str(), H5P_DEFAULT));
  if (!a.valid()) fail(where, "cannot open attribute '" + name + "'");
  return a;
}

void replace_attribute(hid_t obj, const std::string& name) {
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  H5Eclear2(H5E_DEFAULT);
}

template <class T>
void write_scalar_attribute(hid_t obj, const std::string& where, const std::string& name, T value) {
  quiet();
  replace_attribute(obj, name);
  Handle space(H5Screate(H5S_SCALAR));
  Handle a(H5Acreate2(obj, name.c_str(), TypeOf<T>::file(), space.get(), H5P_DEFAULT, H5P_DEFAULT));
  if (!a.valid() || H5Awrite(a.get(), TypeOf<T>::mem(), &value) < 0)
    fail(where, "cannot write attribute '" + name + "'");
}

// A scalar numeric attribute: class and size checked, read as T.
template <class T>
T read_scalar_attribute(hid_t obj, const std::string& where, const std::string& name,
                        H5T_class_t want) {
  Handle a = open_attribute(obj, where, name);
  Handle type(H5Aget_type(a.get()));
  Handle space(H5Aget_space(a.get()));
  if (H5Tget_class(type.get()) != want || H5Sget_simple_extent_npoints(space.get()) != 1)
    throw Error(where + ": attribute '" + name + "' is not a scalar " +
                (want == H5T_FLOAT ? "number" : "integer"));
  T v{};
  if (H5Aread(a.get(), TypeOf<T>::mem(), &v) < 0)
    fail(where, "cannot read attribute '" + name + "'");
  return v;
}

}  // namespace

// ---- Handle ------------------------------------------------------------------------------

Handle& Handle::operator=(Handle&& o) noexcept {
  if (this != &o) {
    reset();
    id_ = o.id_;
    o.id_ = -1;
  }
  return *this;
}

Handle::~Handle() {
  reset();
}

void Handle::reset() {
  if (id_ >= 0) {
    quiet();
    // each kind of identifier by its own close call
    static const std::pair<H5I_type_t, herr_t (*)(hid_t)> closers[] = {
        {H5I_FILE, H5Fclose},      {H5I_GROUP, H5Gclose},    {H5I_DATASET, H5Dclose},
        {H5I_DATASPACE, H5Sclose}, {H5I_DATATYPE, H5Tclose}, {H5I_GENPROP_LST, H5Pclose},
        {H5I_ATTR, H5Aclose}};
    const H5I_type_t type = H5Iget_type(id_);
    for (const auto& [t, close_id] : closers)
      if (t == type) close_id(id_);
    H5Eclear2(H5E_DEFAULT);
  }
  id_ = -1;
}

Lock::Lock() {
  mutex().lock();
}
Lock::~Lock() {
  mutex().unlock();
}

// ---- Group -------------------------------------------------------------------------------

std::string Group::where(const std::string& name) const {
  return file_ + ": " + (name.empty() ? path_ : join(path_, name));
}

Group Group::create_group(const std::string& name) {
  quiet();
  Handle g(H5Gcreate2(h_.get(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
  if (!g.valid()) fail(where(name), "cannot create the group");
  return Group(std::move(g), file_, join(path_, name));
}

Group Group::group(const std::string& name) const {
  quiet();
  const htri_t e = H5Lexists(h_.get(), name.c_str(), H5P_DEFAULT);
  if (e < 0) fail(where(name), "cannot look the group up (damaged group metadata)");
  if (e == 0) throw Error(where(name) + ": missing group");
  Handle g(H5Gopen2(h_.get(), name.c_str(), H5P_DEFAULT));
  if (!g.valid()) fail(where(name), "cannot open the group (not a group, or a corrupt header)");
  return Group(std::move(g), file_, join(path_, name));
}

bool Group::has(const std::string& name) const {
  quiet();
  const htri_t e = H5Lexists(h_.get(), name.c_str(), H5P_DEFAULT);
  if (e < 0) fail(where(name), "cannot look the object up (damaged group metadata)");
  return e > 0;
}

void Group::remove(const std::string& name) {
  quiet();
  if (H5Ldelete(h_.get(), name.c_str(), H5P_DEFAULT) < 0) fail(where(name), "cannot remove");
}

void Group::write(const std::string& n, const std::vector<double>& v, std::size_t c) {
  write_dataset(h_.get(), where(n), n, v, c);
}
void Group::write(const std::string& n, const std::vector<std::int64_t>& v, std::size_t c) {
  write_dataset(h_.get(), where(n), n, v, c);
}
void Group::write(const std::string& n, const std::vector<std::int32_t>& v, std::size_t c) {
  write_dataset(h_.get(), where(n), n, v, c);
}
void Group::write(const std::string& n, const std::vector<std::uint32_t>& v, std::size_t c) {
  write_dataset(h_.get(), where(n), n, v, c);
}
void Group::write(const std::string& n, const std::vector<std::uint8_t>& v, std::size_t c) {
  write_dataset(h_.get(), where(n), n, v, c);
}

template <class T>
std::vector<T> Group::read(const std::string& name, std::size_t cols) const {
  return read_dataset<T>(h_.get(), where(name), name, cols);
}
template std::vector<double> Group::read<double>(const std::string&, std::size_t) const;
template std::vector<std::int64_t> Group::read<std::int64_t>(const std::string&, std::size_t) const;
template std::vector<std::int32_t> Group::read<std::int32_t>(const std::string&, std::size_t) const;
template std::vector<std::uint32_t> Group::read<std::uint32_t>(const std::string&,
                                                               std::size_t) const;
template std::vector<std::uint8_t> Group::read<std::uint8_t>(const std::string&, std::size_t) const;

Shape Group::shape(const std::string& name) const {
  Handle set = open_dataset(h_.get(), where(name), name);
  return shape_of(set.get(), where(name));
}

std::vector<std::pair<std::uint64_t, std::uint64_t>> Group::storage(const std::string& name) const {
  Handle set = open_dataset(h_.get(), where(name), name);
  std::vector<std::pair<std::uint64_t, std::uint64_t>> out;
  for (const Stored& c : stored_parts(set.get(), where(name))) out.emplace_back(c.offset, c.size);
  return out;
}

namespace {

void write_string_attribute(hid_t obj, const std::string& where, const std::string& name,
                            const std::string& value, Text text) {
  quiet();
  replace_attribute(obj, name);
  // fixed-length, stored in the object header and so covered by its checksum (a
  // variable-length string would live in the global heap, which has none); h5py returns
  // it as bytes
  Handle type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type.get(), std::max<std::size_t>(1, value.size()));
  if (text == Text::utf8) {
    H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
    H5Tset_cset(type.get(), H5T_CSET_UTF8);
  } else {
    H5Tset_strpad(type.get(), H5T_STR_NULLTERM);
  }
  Handle space(H5Screate(H5S_SCALAR));
  Handle a(H5Acreate2(obj, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT));
  std::string buf = value;
  if (buf.empty()) buf.push_back('\0');
  if (!a.valid() || H5Awrite(a.get(), type.get(), buf.data()) < 0)
    fail(where, "cannot write attribute '" + name + "'");
}

}  // namespace

void Group::set_attribute(const std::string& name, const std::string& value, Text text) {
  write_string_attribute(h_.get(), where(""), name, value, text);
}

void Group::set_attribute_of(const std::string& object, const std::string& name,
                             const std::string& value, Text text) {
  quiet();
  Handle o(H5Oopen(h_.get(), object.c_str(), H5P_DEFAULT));
  if (!o.valid()) fail(where(object), "cannot open the object");
  write_string_attribute(o.get(), where(object), name, value, text);
}

void Group::set_attribute(const std::string& name, double value) {
  write_scalar_attribute(h_.get(), where(""), name, value);
}
void Group::set_attribute(const std::string& name, std::int64_t value) {
  write_scalar_attribute(h_.get(), where(""), name, value);
}
void Group::set_attribute(const std::string& name, std::uint64_t value) {
  write_scalar_attribute(h_.get(), where(""), name, value);
}

bool Group::has_attribute(const std::string& name) const {
  quiet();
  const htri_t e = H5Aexists(h_.get(), name.c_str());
  if (e < 0) fail(where(""), "cannot read attribute '" + name + "' (damaged object header)");
  return e > 0;
}

void Group::remove_attribute(const std::string& name) {
  quiet();
  if (H5Adelete(h_.get(), name.c_str()) < 0)
    fail(where(""), "cannot remove attribute '" + name + "'");
}

std::string Group::string_attribute(const std::string& name) const {
  Handle a = open_attribute(h_.get(), where(""), name);
  Handle type(H5Aget_type(a.get()));
  Handle space(H5Aget_space(a.get()));
  if (H5Tget_class(type.get()) != H5T_STRING || H5Sget_simple_extent_npoints(space.get()) != 1)
    throw Error(where("") + ": attribute '" + name + "' is not a string");
  // forceline writes fixed-length strings only (set_attribute). A variable-length one is
  // read through the global heap, which has no checksum, and libhdf5 1.10 loops or crashes
  // on a damaged heap collection (seen by fuzz_state: a changed object size in the
  // collection held H5HG_read for good), so such an attribute is refused unread
  const htri_t variable = H5Tis_variable_str(type.get());
  if (variable != 0)
    throw Error(where("") + ": attribute '" + name +
                "' is a variable-length string; forceline writes fixed-length ones (not a "
                "forceline file, or a damaged one)");
  const std::size_t n = H5Tget_size(type.get());
  std::string s(n, '\0');
  if (H5Aread(a.get(), type.get(), s.data()) < 0)
    fail(where(""), "cannot read attribute '" + name + "'");
  s.resize(std::min(n, s.find('\0')));
  return s;
}

double Group::number_attribute(const std::string& name) const {
  return read_scalar_attribute<double>(h_.get(), where(""), name, H5T_FLOAT);
}
std::int64_t Group::integer_attribute(const std::string& name) const {
  return read_scalar_attribute<std::int64_t>(h_.get(), where(""), name, H5T_INTEGER);
}
std::uint64_t Group::unsigned_attribute(const std::string& name) const {
  return read_scalar_attribute<std::uint64_t>(h_.get(), where(""), name, H5T_INTEGER);
}

// ---- File --------------------------------------------------------------------------------

File::File(Handle h, std::string path, std::unique_ptr<Image> image)
    : image_(std::move(image)), file_(std::move(h)), path_(std::move(path)), root_([&] {
        Handle g(H5Gopen2(file_.get(), "/", H5P_DEFAULT));
        if (!g.valid()) fail(path_, "cannot open the root group");
        return Group(std::move(g), path_, "/");
      }()) {}

File::Image::~Image() {
  std::free(data);
}

namespace {

// The core driver's buffer through these callbacks: at close HDF5 "frees" the final image,
// complete with its superblock, and File keeps it to write it out. (H5Fget_file_image on
// a file open for writing gives a corrupt image in HDF5 1.10.8.)
void* image_malloc(std::size_t size, H5FD_file_image_op_t, void* udata) {
  void* p = std::malloc(size);
  if (p) static_cast<File::Image*>(udata)->size = size;
  return p;
}
void* image_memcpy(void* dest, const void* src, std::size_t size, H5FD_file_image_op_t, void*) {
  return std::memcpy(dest, src, size);
}
void* image_realloc(void* ptr, std::size_t size, H5FD_file_image_op_t, void* udata) {
  void* p = std::realloc(ptr, size);
  if (p) static_cast<File::Image*>(udata)->size = size;
  return p;
}
herr_t image_free(void* ptr, H5FD_file_image_op_t op, void* udata) {
  auto* image = static_cast<File::Image*>(udata);
  if (op == H5FD_FILE_IMAGE_OP_FILE_CLOSE && ptr) {
    // the last close is the file's (H5Fcreate may first open and close an old file of
    // that name); File writes it, then frees it
    std::free(image->data);
    image->data = static_cast<char*>(ptr);
    return 0;
  }
  std::free(ptr);
  return 0;
}
void* image_udata_copy(void* udata) {
  return udata;  // one Image per file, owned by File
}
herr_t image_udata_free(void*) {
  return 0;
}

// The end of the file from its superblock (versions 2 and 3: 8-byte addresses, the end of
// file address at byte 28).
std::size_t image_end(const File::Image& image, const std::string& path) {
  static const char signature[8] = {'\211', 'H', 'D', 'F', '\r', '\n', '\032', '\n'};
  if (!image.data || image.size < 36 || std::memcmp(image.data, signature, 8) != 0 ||
      image.data[8] < 2 || image.data[9] != 8)
    throw Error(path + ": HDF5 gave no complete file image to write");
  std::uint64_t end = 0;
  for (int b = 7; b >= 0; --b) end = end << 8 | static_cast<unsigned char>(image.data[28 + b]);
  if (end == 0 || end > image.size) throw Error(path + ": HDF5 gave an inconsistent file image");
  return static_cast<std::size_t>(end);
}

}  // namespace

File File::create(const std::string& path) {
  quiet();
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS));
  // 1.8+ object headers and superblock carry checksums of their own, so damaged metadata
  // (attributes included) is detected as well as damaged payloads
  H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V18, H5F_LIBVER_LATEST);
  H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG);
  // in memory, growing by 1 MiB, no backing store: close() writes the image
  auto image = std::make_unique<Image>();
  H5FD_file_image_callbacks_t callbacks = {image_malloc, image_memcpy,     image_realloc,
                                           image_free,   image_udata_copy, image_udata_free,
                                           image.get()};
  if (H5Pset_fapl_core(fapl.get(), 1 << 20, 0) < 0 ||
      H5Pset_file_image_callbacks(fapl.get(), &callbacks) < 0)
    fail(path, "cannot set up the file in memory");
  Handle f(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get()));
  if (!f.valid()) fail(path, "cannot create the file");
  return File(std::move(f), path, std::move(image));
}

File File::open(const std::string& path, bool writable) {
  quiet();
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    const std::string why = hdf5_reason();
    FILE* probe = std::fopen(path.c_str(), "rb");
    if (!probe) throw Error(path + ": cannot open the file (missing or unreadable)");
    std::fclose(probe);
    throw Error(path + ": not a readable HDF5 file (truncated, damaged or of another format)" +
                why);
  }
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS));
  H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG);
  Handle f(H5Fopen(path.c_str(), writable ? H5F_ACC_RDWR : H5F_ACC_RDONLY, fapl.get()));
  if (!f.valid()) fail(path, "cannot open the HDF5 file (truncated or damaged)");
  return File(std::move(f), path, nullptr);
}

namespace {

// Writes `size` bytes to a new file at `path` (truncating), every error checked;
// `halfway` runs with half of them written.
void write_file(const std::string& path, const char* bytes, std::size_t size,
                const std::function<void()>& halfway) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw Error(path + ": cannot create the file: " + std::strerror(errno));
  std::size_t done = 0;
  auto put = [&](std::size_t upto) {
    while (done < upto) {
      const ssize_t w = ::write(fd, bytes + done, upto - done);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) {
        const int err = w < 0 ? errno : ENOSPC;
        ::close(fd);
        throw Error(path + ": cannot write the file (" + std::to_string(done) + " of " +
                    std::to_string(size) + " bytes written): " + std::strerror(err));
      }
      done += static_cast<std::size_t>(w);
    }
  };
  put(size / 2);
  if (halfway) halfway();
  put(size);
  if (::close(fd) != 0)
    throw Error(path + ": cannot write the file (at close): " + std::strerror(errno));
}

}  // namespace

void File::close(const std::function<void()>& halfway) {
  if (!file_.valid()) return;
  quiet();
  root_ = Group(Handle(), path_, "/");
  if (H5Fflush(file_.get(), H5F_SCOPE_GLOBAL) < 0) fail(path_, "cannot flush the file");
  Handle h = std::move(file_);
  if (H5Fclose(h.release()) < 0) fail(path_, "cannot close the file");
  if (image_) {
    write_file(path_, image_->data, image_end(*image_, path_), halfway);
    image_.reset();
  }
}

File::~File() = default;

}  // namespace forceline::io::h5
