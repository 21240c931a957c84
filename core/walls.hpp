#pragma once
// Analytic walls as in LAMMPS `fix wall/gran`: a contact with an infinite-mass,
// infinite-radius partner (m_eff = m_i, R_eff = R_i), with its own friction mu_w and shear
// history per particle. Planes are normal to an axis; cylinders are along z and may be
// finite (a tube with a bottom rim and a top edge: a zero-thickness surface whose nearest
// point to a sphere is found in the meridional plane, so grains can pass under the rim).
#include <cmath>
#include <limits>
#include <string>

namespace forceline::core {

enum class WallKind { plane, cylinder };

struct Wall {
  WallKind kind = WallKind::plane;
  std::string name;  // for loads and messages ("floor", "left", "tube")
  double mu = 0.5;   // wall friction; 0 = frictionless
  // plane: normal to `axis`, at `position` (LAMMPS xplane/yplane/zplane)
  int axis = 2;
  double position = 0.0;
  // cylinder along z: centre (cx, cy), radius; z extent [zlo, zhi] (infinite by default)
  double cx = 0.0, cy = 0.0, radius = 1.0;
  double zlo = -std::numeric_limits<double>::infinity();
  double zhi = std::numeric_limits<double>::infinity();
  // rigid translation velocity (plane: along its axis; cylinder: along z)
  double velocity = 0.0;

  // Moves the wall by its velocity over dt.
  void advance(double dt) {
    if (velocity == 0.0) return;
    if (kind == WallKind::plane) {
      position += velocity * dt;
    } else {
      zlo += velocity * dt;
      zhi += velocity * dt;
    }
  }
};

// How far height z lies beyond a cylinder's ends (below zlo: negative; within: 0).
inline double beyond_ends(const Wall& w, double z) {
  if (z < w.zlo) return z - w.zlo;
  if (z > w.zhi) return z - w.zhi;
  return 0.0;
}

// The vector from a wall's nearest point to a sphere centre; false when farther than R.
// Conventions of fix wall/gran: del = centre - contact point, contact when |del| <= R.
inline bool wall_separation(const Wall& w, double x, double y, double z, double R, double& dx,
                            double& dy, double& dz) {
  if (w.kind == WallKind::plane) {
    dx = dy = dz = 0.0;
    const double p[3] = {x, y, z};
    const double d = p[w.axis] - w.position;
    if (std::fabs(d) > R) return false;
    (w.axis == 0 ? dx : w.axis == 1 ? dy : dz) = d;
    return true;
  }
  const double ox = x - w.cx, oy = y - w.cy;
  const double delxy = std::sqrt(ox * ox + oy * oy);
  const double drho = delxy - w.radius;  // < 0 inside
  if (std::fabs(drho) > R || delxy == 0.0) return false;
  const double dzz = beyond_ends(w, z);
  if (dzz * dzz + drho * drho > R * R) return false;
  dx = drho / delxy * ox;
  dy = drho / delxy * oy;
  dz = dzz;
  return true;
}

// True when a point lies within `reach` of the wall's surface (the Euclidean distance to the
// plane, or to the tube's surface including its rim, computed as wall_separation computes
// it). The distance is 1-Lipschitz in the point, which is what lets a candidate list built
// at a neighbour build (reach = R + skin) hold until the next one (moves below skin / 2).
inline bool wall_within(const Wall& w, double x, double y, double z, double reach) {
  if (w.kind == WallKind::plane) {
    const double p[3] = {x, y, z};
    return std::fabs(p[w.axis] - w.position) <= reach;
  }
  const double ox = x - w.cx, oy = y - w.cy;
  const double drho = std::sqrt(ox * ox + oy * oy) - w.radius;
  const double dzz = beyond_ends(w, z);
  return dzz * dzz + drho * drho <= reach * reach;
}

// The same surface (kind and the numbers that place it; not its friction or velocity).
inline bool same_surface(const Wall& a, const Wall& b) {
  return a.kind == b.kind && a.axis == b.axis && a.position == b.position && a.cx == b.cx &&
         a.cy == b.cy && a.radius == b.radius && a.zlo == b.zlo && a.zhi == b.zhi;
}

}  // namespace forceline::core
