#include "io/foreign_hdf5.hpp"

#include <hdf5.h>

#include <stdexcept>

#include "io/hdf5_file.hpp"

namespace forceline::io {

ForeignHdf5::ForeignHdf5(const std::string& path) : path_(path) {
  h5::Lock lock;
  H5E_auto2_t func;
  H5Eget_auto2(H5E_DEFAULT, &func, &saved_data_);
  saved_func_ = reinterpret_cast<void*>(func);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // our messages, not HDF5's stack dumps
  file_ = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file_ < 0) {
    H5Eset_auto2(H5E_DEFAULT, func, saved_data_);
    throw std::runtime_error(path + ": cannot open as HDF5");
  }
}

ForeignHdf5::~ForeignHdf5() {
  h5::Lock lock;
  H5Fclose(file_);
  H5Eset_auto2(H5E_DEFAULT, reinterpret_cast<H5E_auto2_t>(saved_func_), saved_data_);
}

bool ForeignHdf5::has(const std::string& name) const {
  h5::Lock lock;
  return H5Lexists(file_, name.c_str(), H5P_DEFAULT) > 0;
}

std::vector<double> ForeignHdf5::read_1d(const std::string& name) const {
  h5::Lock lock;
  const hid_t set = H5Dopen2(file_, name.c_str(), H5P_DEFAULT);
  if (set < 0) throw std::runtime_error(path_ + ": cannot open dataset " + name);
  const hid_t space = H5Dget_space(set);
  const int rank = H5Sget_simple_extent_ndims(space);
  hsize_t dims[2] = {0, 0};
  H5Sget_simple_extent_dims(space, dims, nullptr);
  std::vector<double> v;
  herr_t st = -1;
  if (rank == 1) {
    v.resize(dims[0]);
    st = v.empty() ? 0 : H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  }
  H5Sclose(space);
  H5Dclose(set);
  if (rank != 1) throw std::runtime_error(path_ + ": " + name + " must be 1-D");
  if (st < 0) throw std::runtime_error(path_ + ": cannot read " + name);
  return v;
}

}  // namespace forceline::io
