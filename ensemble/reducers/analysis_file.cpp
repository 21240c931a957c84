#include "ensemble/reducers/analysis_file.hpp"

#include <stdexcept>
#include <utility>

#include "io/foreign_hdf5.hpp"
#include "io/hdf5_file.hpp"

namespace forceline::ensemble::reducers {

namespace {

NamedProfile read_profile(const io::h5::Group& root, const std::string& group,
                          const std::string& quantity) {
  const auto g = root.group(group);
  NamedProfile p;
  p.quantity = quantity;
  p.coordinate = g.read<double>("coordinate");
  p.value = g.read<double>("value");
  if (g.has("stderr")) p.standard_error = g.read<double>("stderr");
  if (p.value.size() != p.coordinate.size() ||
      (!p.standard_error.empty() && p.standard_error.size() != p.value.size()))
    throw io::h5::Error(root.file() + ": " + group +
                        ": coordinate, value and stderr lengths differ");
  return p;
}

std::optional<DriftFit> read_cubic(const io::h5::Group& drift) {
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
  io::h5::Lock lock;
  const auto f = io::h5::File::open(path);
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
  for (const auto& [group, quantity] :
       {std::pair{"base_sigma_zz_rw", "base_sigma_zz"}, std::pair{"wall_shear_rw", "wall_shear"}}) {
    NamedProfile p = read_profile(root, group, quantity);
    if (!p.coordinate.empty()) a.random_walks.push_back(std::move(p));
  }
  return a;
}

// ---- the comparison layout from any HDF5 file (io::ForeignHdf5: other tools write it
// without forceline's chunking and checksums)

std::vector<NamedProfile> read_comparison_profiles(const std::string& path,
                                                   const std::vector<std::string>& quantities) {
  const io::ForeignHdf5 f(path);
  std::vector<NamedProfile> out;
  for (const std::string& q : quantities) {
    if (!f.has(q)) continue;
    NamedProfile o;
    o.quantity = q;
    o.coordinate = f.read_1d(q + "/coordinate");
    o.value = f.read_1d(q + "/value");
    if (f.has(q + "/stderr")) o.standard_error = f.read_1d(q + "/stderr");
    if (o.value.size() != o.coordinate.size() ||
        (!o.standard_error.empty() && o.standard_error.size() != o.value.size()))
      throw std::runtime_error(path + ": " + q + ": coordinate, value and stderr lengths differ");
    out.push_back(std::move(o));
  }
  if (out.empty()) throw std::runtime_error(path + ": no comparison groups (see docs/CLOSURE.md)");
  return out;
}

}  // namespace forceline::ensemble::reducers
