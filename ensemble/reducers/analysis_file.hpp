#pragma once
// The reader of what write_analysis writes (docs/FORMATS.md, "Analysis"): one schema, one
// owner. The pipeline and the closure comparison read analysis.h5 through it, the file
// opened once. Also the comparison layout read from any HDF5 file (docs/CLOSURE.md), which
// other tools may write without forceline's chunking and checksums.
#include <optional>
#include <string>
#include <vector>

#include "ensemble/reducers/analysis.hpp"
#include "ensemble/reducers/drift_fits.hpp"

namespace forceline::ensemble::reducers {

// One traction or stress profile in the comparison layout (a group with 1-D datasets
// coordinate, value and, optionally, stderr).
struct NamedProfile {
  std::string quantity;
  std::vector<double> coordinate, value, standard_error;  // standard_error may be empty
};

struct AnalysisFile {
  // /drift: u(c) over the depth window, c from -R to R (Cartesian) or 0 to R
  std::vector<double> u_profile_coordinate, u_profile;
  std::optional<DriftFit> cubic;  // /drift/fits/cubic (piles; absent: too few bins with walks)
  double D_x = 0, D_y = 0;        // /diffusivity
  // /balance, per state
  std::vector<double> dem_error, residual_fraction, walk_conservation;
  // the DEM's profiles present, in the closure's order: base_sigma_zz, base_sigma_xz,
  // wall_shear, mean_sigma_zz
  std::vector<NamedProfile> dem;
  // the random walks' tractions under the DEM names (base_sigma_zz_rw as base_sigma_zz,
  // wall_shear_rw as wall_shear), with stderr; empty profiles left out
  std::vector<NamedProfile> random_walks;
};

// Throws io::h5::Error naming the file and the object missing or damaged.
AnalysisFile read_analysis(const std::string& path);

// The groups of `quantities` present at the root of any HDF5 file, in that order. Throws
// std::runtime_error naming the file and what is wrong (not HDF5, a dataset not 1-D,
// lengths that differ, none of the groups).
std::vector<NamedProfile> read_comparison_profiles(const std::string& path,
                                                   const std::vector<std::string>& quantities);

}  // namespace forceline::ensemble::reducers
