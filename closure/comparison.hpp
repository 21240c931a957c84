#pragma once
// Model against measurement: the DEM's (or the random walks') boundary tractions and mean
// stress, read as plain arrays of (coordinate, value, stderr), compared with a solution by
// linear interpolation of the model at the measured coordinates.
//
// Quantities and their coordinate:
//   base_sigma_zz, base_sigma_xz   x or r on the base (d_p)
//   wall_shear (right/outer wall), wall_shear_left, mean_sigma_zz
//                                  height above the base (d_p, the DEM's z up); the model's
//                                  depth is H - height
// Files: CSV with the header quantity,coordinate,value,stderr (stderr may be empty or 0).
// HDF5 files (one group per quantity holding 1-D datasets coordinate, value and, optionally,
// stderr; docs/CLOSURE.md) are read by the reducers, who own that layout
// (ensemble/reducers/analysis_file.hpp): closure reads no HDF5 of theirs.
#include <string>
#include <vector>

#include "closure/solution.hpp"

namespace forceline::closure {

struct Observation {
  std::string quantity;
  std::vector<double> coordinate, value, standard_error;  // standard_error may be empty
};

struct ComparisonRow {
  std::string quantity;
  std::size_t points = 0;   // compared
  std::size_t skipped = 0;  // outside the model's region
  double l2 = 0;            // sqrt(mean((model - measured)^2))
  double max_abs = 0;       // max |model - measured|
  double rms_measured = 0;  // sqrt(mean(measured^2)), to judge l2 against
  // mean(((model - measured)/stderr)^2) over the chi2_points compared points that have a
  // positive standard error (an empty DEM bin has value and error 0: no error to weigh by);
  // NaN where none has one
  double chi2_per_point = 0;
  std::size_t chi2_points = 0;
};

const std::vector<std::string>& comparison_quantities();
// The CSV layout. Throws std::runtime_error naming the file and what is wrong.
std::vector<Observation> read_observations(const std::string& path);
std::vector<ComparisonRow> compare(const Solution& solution, double depth,
                                   const std::vector<Observation>& observations);
std::string comparison_csv(const std::vector<ComparisonRow>& rows);

}  // namespace forceline::closure
