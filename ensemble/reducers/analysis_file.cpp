#include "ensemble/reducers/analysis_file.hpp"

#include <hdf5.h>

#include <stdexcept>
#include <utility>

#include "ensemble/hdf5_file.hpp"

namespace forceline::ensemble::reducers {

namespace {

NamedProfile read_profile(const h5::Group& root, const std::string& group,
                          const std::string& quantity) {
  const auto g = root.group(group);
  NamedProfile p;
  p.quantity = quantity;
  p.coordinate = g.read<double>("coordinate");
  p.value = g.read<double>("value");
  if (g.has("stderr")) p.standard_error = g.read<double>("stderr");
  if (p.value.size() != p.coordinate.size() ||
      (!p.standard_error.empty() && p.standard_error.size() != p.value.size()))
    throw h5::Error(root.file() + ": " + group + ": coordinate, value and stderr lengths differ");
  return p;
}

std::optional<DriftFit> read_cubic(const h5::Group& drift) {
  if (!drift.has("fits/cubic")) return std::nullopt;
  const auto c = drift.group("fits/cubic");
  DriftFit fit;
  fit.form = "cubic";
  fit.params = c.read<double>("params");
  fit.rms = c.number_attribute("rms");
  fit.points = static_cast<int>(c.integer_attribute("points"));
  return fit;
}

}  // namespace

AnalysisFile read_analysis(const std::string& path) {
  h5::Lock lock;
  const auto f = h5::File::open(path);
  const auto& root = f.root();
  AnalysisFile a;
  const auto drift = root.group("drift");
  a.u_profile_coordinate = drift.read<double>("u_profile_coordinate");
  a.u_profile = drift.read<double>("u_profile");
  a.cubic = read_cubic(drift);
  const auto dif = root.group("diffusivity");
  a.D_x = dif.number_attribute("D_x");
  a.D_y = dif.number_attribute("D_y");
  const auto bal = root.group("balance");
  a.dem_error = bal.read<double>("dem_error");
  a.residual_fraction = bal.read<double>("residual_fraction");
  a.walk_conservation = bal.read<double>("walk_conservation");
  for (const char* q : {"base_sigma_zz", "base_sigma_xz", "wall_shear", "mean_sigma_zz"})
    if (root.has(q)) a.dem.push_back(read_profile(root, q, q));
  for (const auto& [group, quantity] : {std::pair{"base_sigma_zz_rw", "base_sigma_zz"},
                                        std::pair{"wall_shear_rw", "wall_shear"}}) {
    NamedProfile p = read_profile(root, group, quantity);
    if (!p.coordinate.empty()) a.random_walks.push_back(std::move(p));
  }
  return a;
}

// ---- the comparison layout from any HDF5 file (raw C API: h5::File demands forceline's
// own chunked, checksummed datasets)

namespace {

std::vector<double> read_1d(hid_t file, const std::string& name, const std::string& path) {
  const hid_t set = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
  if (set < 0) throw std::runtime_error(path + ": cannot open dataset " + name);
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
  if (rank != 1) throw std::runtime_error(path + ": " + name + " must be 1-D");
  if (st < 0) throw std::runtime_error(path + ": cannot read " + name);
  return v;
}

std::vector<NamedProfile> read_groups(hid_t f, const std::string& path,
                                      const std::vector<std::string>& quantities) {
  std::vector<NamedProfile> out;
  for (const std::string& q : quantities) {
    if (H5Lexists(f, q.c_str(), H5P_DEFAULT) <= 0) continue;
    NamedProfile o;
    o.quantity = q;
    o.coordinate = read_1d(f, q + "/coordinate", path);
    o.value = read_1d(f, q + "/value", path);
    if (H5Lexists(f, (q + "/stderr").c_str(), H5P_DEFAULT) > 0)
      o.standard_error = read_1d(f, q + "/stderr", path);
    if (o.value.size() != o.coordinate.size() ||
        (!o.standard_error.empty() && o.standard_error.size() != o.value.size()))
      throw std::runtime_error(path + ": " + q + ": coordinate, value and stderr lengths differ");
    out.push_back(std::move(o));
  }
  return out;
}

}  // namespace

std::vector<NamedProfile> read_comparison_profiles(const std::string& path,
                                                   const std::vector<std::string>& quantities) {
  h5::Lock lock;
  H5E_auto2_t func;
  void* data;
  H5Eget_auto2(H5E_DEFAULT, &func, &data);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // our messages, not HDF5's stack dumps
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  std::vector<NamedProfile> out;
  try {
    if (f < 0) throw std::runtime_error(path + ": cannot open as HDF5");
    out = read_groups(f, path, quantities);
  } catch (...) {
    if (f >= 0) H5Fclose(f);
    H5Eset_auto2(H5E_DEFAULT, func, data);
    throw;
  }
  H5Fclose(f);
  H5Eset_auto2(H5E_DEFAULT, func, data);
  if (out.empty()) throw std::runtime_error(path + ": no comparison groups (see docs/CLOSURE.md)");
  return out;
}

}  // namespace forceline::ensemble::reducers
