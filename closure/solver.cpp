#include "closure/solver.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "closure/tridiagonal.hpp"

namespace forceline::closure {

namespace {

using Eigen::VectorXd;

// Bernoulli function B(p) = p / (e^p - 1), B(0) = 1; B(-p) = B(p) + p.
double bernoulli(double p) {
  if (std::fabs(p) < 1e-10) return 1.0 - 0.5 * p;
  return p / std::expm1(p);
}

// The depth-dependent lateral grid of one level: faces uniform in the mapped coordinate
// between the bounds, and the field values the fluxes need there.
struct Level {
  double z = 0;
  double delta = 0;                // spacing of faces and of centres
  VectorXd xf, xc;                 // faces (N+1), centres (N)
  VectorXd uf;                     // drift at the faces
  VectorXd Dc;                     // diffusivity at the centres
  double D_left = 0, D_right = 0;  // diffusivity on the end faces (walls)
};

class Integrator {
 public:
  explicit Integrator(const Problem& p)
      : p_(p),
        g_(p.geometry),
        n_(p.lateral_cells),
        axi_(g_.coordinates == Coordinates::axisymmetric),
        periodic_(g_.left_boundary.kind == BoundaryKind::periodic) {}

  Solution run();

 private:
  const Problem& p_;
  const Geometry& g_;
  const int n_;
  const bool axi_, periodic_;

  double phi(double x) const { return axi_ ? 0.5 * x * x : x; }  // measure primitive
  double face_measure(double x) const { return axi_ ? x : 1.0; }

  void fill_level(double z, Level& L) const {
    L.z = z;
    const double a = g_.left(z), b = g_.right(z);
    L.xf.resize(n_ + 1);
    L.xc.resize(n_);
    L.delta = (b - a) / n_;
    for (int f = 0; f <= n_; ++f) L.xf[f] = a + (b - a) * (static_cast<double>(f) / n_);
    L.xf[n_] = b;
    for (int j = 0; j < n_; ++j) L.xc[j] = 0.5 * (L.xf[j] + L.xf[j + 1]);
    Variables v{0, z, g_.radius, b, g_.depth};
    L.uf.resize(n_ + 1);
    for (int f = 0; f <= n_; ++f) {
      v.x = L.xf[f];
      L.uf[f] = p_.drift(v);
    }
    L.Dc.resize(n_);
    for (int j = 0; j < n_; ++j) {
      v.x = L.xc[j];
      L.Dc[j] = p_.diffusivity(v);
    }
    v.x = a;
    L.D_left = p_.diffusivity(v);
    v.x = b;
    L.D_right = p_.diffusivity(v);
    for (int f = 0; f <= n_; ++f)
      if (!std::isfinite(L.uf[f]))
        throw std::runtime_error("/drift: not finite at x = " + std::to_string(L.xf[f]) +
                                 ", z = " + std::to_string(z));
    for (int j = 0; j < n_; ++j)
      if (!(L.Dc[j] >= 0) || !std::isfinite(L.Dc[j]))
        throw std::runtime_error("/diffusivity: must be finite and >= 0 (x = " +
                                 std::to_string(L.xc[j]) + ", z = " + std::to_string(z) + ")");
  }

  // Flux per unit face measure through face f, F = ca * sigma_left - cb * sigma_right, for
  // u sigma - d(D sigma)/dx relative to a face moving at w: the Scharfetter-Gummel flux,
  // exact for constant coefficients across the face, central (second order) when the cell
  // Peclet number is small and upwind when it is large; ca, cb >= 0 always (positivity).
  void face_flux(const Level& L, int f, double w, double& ca, double& cb) const {
    const int left = f == 0 ? n_ - 1 : f - 1;  // f == 0 only when periodic
    const int right = f == n_ ? 0 : f;
    const double Dl = L.Dc[left], Dr = L.Dc[right];
    const double v = L.uf[f] - (Dr - Dl) / L.delta - w;  // d(D sigma)/dx = D sigma' + D' sigma
    const double Df = 0.5 * (Dl + Dr);
    if (Df > 0) {
      const double pe = v * L.delta / Df;
      const double k = Df / L.delta;
      cb = k * bernoulli(pe);
      ca = cb + k * pe;    // = k B(-pe)
      if (ca < 0) ca = 0;  // round-off only
    } else {
      ca = std::max(v, 0.0);
      cb = std::max(-v, 0.0);
    }
  }

  // Wall flux per unit face measure, F = c * sigma_cell, from eq. 2.6:
  // sigma_xz = (1 + alpha) u sigma_w - sigma_w dD/dx with the wall value sigma_w extrapolated
  // from the cell with the wall gradient -alpha u sigma_w / D (second order).
  double wall_flux(const Level& L, bool right_end, double alpha) const {
    const int cell = right_end ? n_ - 1 : 0;
    const double uw = right_end ? L.uf[n_] : L.uf[0];
    const double Dw = right_end ? L.D_right : L.D_left;
    const double normal = right_end ? 1.0 : -1.0;
    const double half = 0.5 * L.delta;
    const double dD = normal * (Dw - L.Dc[cell]) / half;
    double extrap = 1.0;
    if (Dw > 0) {
      const double denom = 1.0 + normal * half * alpha * uw / Dw;
      if (denom > 0.5) extrap = 1.0 / denom;
    }
    return ((1.0 + alpha) * uw - dD) * extrap;
  }

  // Flux coefficients at a level, multiplied by the face measure: G_f = A_f s_{f-1} - B_f s_f
  // on interior (and periodic) faces, G = Gl * s_0 on the left end, G = Gr * s_{N-1} on the
  // right end. w holds the face velocities (relative frame), measure the face measures.
  struct Coeffs {
    VectorXd A, B;
    double Gl = 0, Gr = 0;
  };
  void coefficients(const Level& L, const VectorXd& w, const VectorXd& measure, Coeffs& c) const {
    c.A.setZero(n_ + 1);
    c.B.setZero(n_ + 1);
    c.Gl = c.Gr = 0;
    if (!(L.delta > 0)) return;
    for (int f = 1; f < n_; ++f) {
      double ca, cb;
      face_flux(L, f, w[f], ca, cb);
      c.A[f] = measure[f] * ca;
      c.B[f] = measure[f] * cb;
    }
    if (periodic_) {
      double ca, cb;
      face_flux(L, 0, 0.0, ca, cb);
      c.A[0] = c.A[n_] = measure[0] * ca;
      c.B[0] = c.B[n_] = measure[0] * cb;
    }
    if (g_.left_boundary.kind == BoundaryKind::wall)
      c.Gl = measure[0] * wall_flux(L, false, g_.left_boundary.alpha);
    if (g_.right_boundary.kind == BoundaryKind::wall)
      c.Gr = measure[n_] * wall_flux(L, true, g_.right_boundary.alpha);
  }

  // Face fluxes G (N+1) for sigma with coefficients c.
  void fluxes(const Coeffs& c, const VectorXd& s, VectorXd& G) const {
    G.setZero(n_ + 1);
    for (int f = 1; f < n_; ++f) G[f] = c.A[f] * s[f - 1] - c.B[f] * s[f];
    if (periodic_) G[0] = G[n_] = c.A[0] * s[n_ - 1] - c.B[0] * s[0];
    G[0] += c.Gl * s[0];
    G[n_] += c.Gr * s[n_ - 1];
  }

  // Integral over [z0, z1] of each cell's measure, exact: Simpson on each piece where the
  // bounds are linear (the cell measure is then quadratic in z).
  void cell_volume_integrals(double z0, double z1, const std::vector<double>& bp,
                             VectorXd& I) const {
    I.setZero(n_);
    double lo = z0;
    for (std::size_t k = 0; k <= bp.size(); ++k) {
      const double hi = k < bp.size() ? std::min(bp[k], z1) : z1;
      if (!(hi > lo)) continue;
      const double zs[3] = {lo, 0.5 * (lo + hi), hi};
      const double wts[3] = {1.0, 4.0, 1.0};
      for (int q = 0; q < 3; ++q) {
        const double a = g_.left(zs[q]), b = g_.right(zs[q]);
        double xl = a;
        for (int j = 0; j < n_; ++j) {
          const double xr = j + 1 == n_ ? b : a + (b - a) * (static_cast<double>(j + 1) / n_);
          I[j] += (hi - lo) / 6.0 * wts[q] * (phi(xr) - phi(xl));
          xl = xr;
        }
      }
      lo = hi;
    }
  }

  void cell_measures(const Level& L, VectorXd& V) const {
    V.resize(n_);
    for (int j = 0; j < n_; ++j) V[j] = phi(L.xf[j + 1]) - phi(L.xf[j]);
  }

  // Physical sigma_xz on the faces of a level (no grid motion), for output.
  void physical_shear(const Level& L, const Level* previous, const VectorXd& s,
                      VectorXd& out) const {
    out.setZero(n_ + 1);
    if (!(L.delta > 0)) return;
    VectorXd ones = VectorXd::Ones(n_ + 1), zero = VectorXd::Zero(n_ + 1), G;
    Coeffs c;
    coefficients(L, zero, ones, c);
    fluxes(c, s, G);
    for (int f = 0; f <= n_; ++f) out[f] = G[f];
    // Free surfaces: sigma_xz = sigma_zz dX/dz (traction-free, weight-conserving).
    auto bound_slope = [&](const PiecewiseLinear& b) {
      if (previous && L.z > previous->z) return (b(L.z) - b(previous->z)) / (L.z - previous->z);
      return b.slope(L.z);
    };
    if (g_.left_boundary.kind == BoundaryKind::zero_flux) out[0] = s[0] * bound_slope(g_.left);
    if (g_.right_boundary.kind == BoundaryKind::zero_flux)
      out[n_] = s[n_ - 1] * bound_slope(g_.right);
    if (g_.left_boundary.kind == BoundaryKind::zero_flux && L.xf[0] == 0.0) out[0] = 0.0;  // axis
  }
};

Solution Integrator::run() {
  const auto t0 = std::chrono::steady_clock::now();
  const int nz = p_.depth_steps;
  const double z_begin = p_.z_start, z_end = g_.depth;
  const double dz = (z_end - z_begin) / nz;
  const double az = g_.azimuthal_factor();
  const std::vector<double> bp = g_.breakpoints();

  Solution sol;
  sol.coordinates = g_.coordinates;
  sol.azimuthal_factor = az;
  sol.left_wall = g_.left_boundary.kind == BoundaryKind::wall;
  sol.right_wall = g_.right_boundary.kind == BoundaryKind::wall;
  sol.scheme = to_string(p_.scheme);
  const int every = std::max(1, p_.store_every);
  const int stored = nz / every + 1 + (nz % every != 0 ? 1 : 0);
  sol.x_centres.resize(stored, n_);
  sol.x_faces.resize(stored, n_ + 1);
  sol.sigma_zz.resize(stored, n_);
  sol.sigma_xz.resize(stored, n_ + 1);
  sol.area.resize(stored);
  sol.load.resize(stored);
  sol.mean_sigma_zz.resize(stored);
  sol.wall_shear_left.resize(stored);
  sol.wall_shear_right.resize(stored);

  Level cur, next;
  fill_level(z_begin, cur);
  VectorXd s = VectorXd::Zero(n_), V, Vn, I, rhs(n_), lower(n_), diag(n_), upper(n_), scratch(n_);
  if (p_.initial && cur.delta > 0)
    for (int j = 0; j < n_; ++j) s[j] = p_.initial(cur.xc[j]);
  cell_measures(cur, V);
  sol.initial_load = az * V.dot(s);
  sol.min_sigma_zz = s.size() ? s.minCoeff() : 0.0;

  int slot = 0;
  Level prev_level;
  auto store = [&](const Level& L, const Level* before) {
    sol.z.push_back(L.z);
    sol.x_centres.row(slot) = L.xc.transpose();
    sol.x_faces.row(slot) = L.xf.transpose();
    sol.sigma_zz.row(slot) = s.transpose();
    VectorXd shear;
    physical_shear(L, before, s, shear);
    sol.sigma_xz.row(slot) = shear.transpose();
    VectorXd Vl;
    cell_measures(L, Vl);
    sol.area[slot] = Vl.sum();
    sol.load[slot] = az * Vl.dot(s);
    sol.mean_sigma_zz[slot] = sol.area[slot] > 0 ? sol.load[slot] / (az * sol.area[slot]) : 0.0;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    sol.wall_shear_left[slot] = sol.left_wall ? -sol.sigma_xz(slot, 0) : nan;
    sol.wall_shear_right[slot] = sol.right_wall ? sol.sigma_xz(slot, n_) : nan;
    ++slot;
  };
  store(cur, nullptr);

  VectorXd residual(n_), correction(n_), Gnew;
  VectorXd w(n_ + 1), m_old(n_ + 1), m_new(n_ + 1), mbar(n_ + 1), Gold;
  Coeffs c_old, c_new;
  for (int step = 0; step < nz; ++step) {
    const double z1 = step + 1 == nz ? z_end : z_begin + (step + 1) * dz;
    const double h = z1 - cur.z;
    prev_level = cur;
    fill_level(z1, next);
    cell_measures(next, Vn);
    const bool be =
        p_.scheme == DepthScheme::backward_euler || step < p_.startup_steps || !(cur.delta > 0);
    const double theta = be ? 1.0 : 0.5;
    // Face velocities from the exact swept measure, so a uniform sigma stays uniform (the
    // geometric conservation law) and cell volumes change consistently.
    for (int f = 0; f <= n_; ++f) {
      m_old[f] = face_measure(cur.xf[f]);
      m_new[f] = face_measure(next.xf[f]);
      mbar[f] = theta * m_new[f] + (1 - theta) * m_old[f];
      const double swept = (phi(next.xf[f]) - phi(cur.xf[f])) / h;
      w[f] = mbar[f] > 0 ? swept / mbar[f] : 0.0;
    }
    coefficients(next, w, m_new, c_new);
    cell_volume_integrals(cur.z, z1, bp, I);
    for (int j = 0; j < n_; ++j) rhs[j] = V[j] * s[j] + p_.rho_g * I[j];
    double wall_l = 0, wall_r = 0;  // integrals of G over the step at the ends
    if (theta < 1.0) {
      coefficients(cur, w, m_old, c_old);
      fluxes(c_old, s, Gold);
      for (int j = 0; j < n_; ++j) rhs[j] -= h * (1 - theta) * (Gold[j + 1] - Gold[j]);
      wall_l += h * (1 - theta) * c_old.Gl * s[0];
      wall_r += h * (1 - theta) * c_old.Gr * s[n_ - 1];
    }
    const double k = h * theta;
    for (int j = 0; j < n_; ++j) {
      diag[j] = Vn[j] + k * (c_new.A[j + 1] + c_new.B[j]);
      lower[j] = -k * c_new.A[j];
      upper[j] = -k * c_new.B[j + 1];
    }
    // Non-periodic: A and B vanish on the end faces, whose fluxes are the wall terms alone.
    diag[0] -= k * c_new.Gl;
    diag[n_ - 1] += k * c_new.Gr;
    // The diagonal V + k (A + B) rounds away low bits of the cell measure V when k (A + B)
    // is much larger, and the step's load balance error is the sum of its residuals; one
    // refinement with the residual in flux form (which telescopes) restores the balance to
    // round-off of the loads themselves.
    if (periodic_) {
      solve_cyclic_tridiagonal(lower, diag, upper, rhs, s);
    } else {
      solve_tridiagonal(lower, diag, upper, rhs, s, scratch);
    }
    fluxes(c_new, s, Gnew);
    for (int j = 0; j < n_; ++j)
      residual[j] = (rhs[j] - Vn[j] * s[j]) - k * (Gnew[j + 1] - Gnew[j]);
    if (periodic_) {
      solve_cyclic_tridiagonal(lower, diag, upper, residual, correction);
    } else {
      solve_tridiagonal(lower, diag, upper, residual, correction, scratch);
    }
    s += correction;
    wall_l += k * c_new.Gl * s[0];
    wall_r += k * c_new.Gr * s[n_ - 1];
    sol.wall_load_left -= az * wall_l;  // left wall carries weight when the flux is towards -x
    sol.wall_load_right += az * wall_r;
    sol.min_sigma_zz = std::min(sol.min_sigma_zz, s.minCoeff());
    std::swap(cur, next);
    std::swap(V, Vn);
    if ((step + 1) % every == 0 || step + 1 == nz) store(cur, &prev_level);
  }
  sol.base_load = sol.load[slot - 1];
  sol.weight = p_.rho_g * az * g_.volume(z_begin, z_end);
  sol.solve_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return sol;
}

}  // namespace

Solution solve(const Problem& problem) {
  problem.validate();
  return Integrator(problem).run();
}

}  // namespace forceline::closure
