#pragma once
// What a closure solve returns: the fields at the stored depth levels and the integrated
// load balance over every step. Sign conventions (SPEC section 1): stresses compression
// positive; z is the depth below the free surface (a pile's apex plane); sigma_xz is the
// tensor component of eq. 2.5a (the lateral flux of sigma_zz); wall shears are positive when
// the wall carries weight (= +sigma_xz at the right/outer wall, -sigma_xz at the left/inner).
#include <string>
#include <vector>

#include <Eigen/Core>

#include "closure/geometry.hpp"

namespace forceline::closure {

struct Solution {
  Coordinates coordinates = Coordinates::cartesian;
  double azimuthal_factor = 1.0;  // 2 pi (axisymmetric) or 1 (per unit thickness)
  bool left_wall = false, right_wall = false;

  std::vector<double> z;            // stored depths, the last one is the base
  Eigen::MatrixXd x_centres;        // levels x N, cell centres (the grid follows moving bounds)
  Eigen::MatrixXd x_faces;          // levels x (N + 1)
  Eigen::MatrixXd sigma_zz;         // levels x N, cell averages
  Eigen::MatrixXd sigma_xz;         // levels x (N + 1), on the faces (walls and surfaces included)
  Eigen::VectorXd area;             // cross-section measure (per radian when axisymmetric)
  Eigen::VectorXd load;             // vertical load through the cross-section (whole, x 2 pi)
  Eigen::VectorXd mean_sigma_zz;    // load / whole area; 0 where the area is 0 (apex)
  Eigen::VectorXd wall_shear_left;  // carried-weight positive; NaN if no wall there
  Eigen::VectorXd wall_shear_right;

  // Load balance over all steps (whole region, x 2 pi when axisymmetric).
  double initial_load = 0;    // load at z_start (surcharge)
  double weight = 0;          // rho g times the region's volume, exact for its shape
  double base_load = 0;       // load through the base cross-section
  double wall_load_left = 0;  // integral of the wall shear over the wall, carried weight > 0
  double wall_load_right = 0;
  double min_sigma_zz = 0;  // smallest cell value met in any step (positivity check)
  double solve_seconds = 0;
  std::string scheme;

  // (base + walls - weight - initial) / (weight + initial): round-off for a conservative scheme.
  double balance_error() const {
    return (base_load + wall_load_left + wall_load_right - weight - initial_load) /
           (weight + initial_load);
  }
  Eigen::Index levels() const { return static_cast<Eigen::Index>(z.size()); }
  // Cell-centred sigma_xz at a stored level (mean of the two faces).
  Eigen::VectorXd sigma_xz_centres(Eigen::Index level) const;
};

}  // namespace forceline::closure
