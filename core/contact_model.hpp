#pragma once
// Frictional contact laws of LAMMPS `pair gran/hooke/history` and `gran/hertz/history`
// (and `fix wall/gran` for walls), SPEC section 2. The law is a Params struct fixed for the
// run plus a stateless inline kernel of (params, pair state, shear history); the driver
// picks the law once, outside the hot loop, through the template parameter.
#include <cmath>

namespace forceline::core {

enum class ContactLaw { hooke, hertz };

// The tangential stiffness where none is given: 2/7 k_n (Silbert 2001), computed as LAMMPS
// computes it for a NULL Kt, `kt = kn * 2.0/7.0` (PairGranHookeHistory::settings and
// FixWallGran, src/GRANULAR), i.e. (kn * 2) / 7: a config without kt and a LAMMPS input
// with NULL then hold the same bits (2.0 / 7.0 * kn is one ulp away for kn = 2e5).
constexpr double default_kt(double kn) {
  return kn * 2.0 / 7.0;
}

// The contact law's parameters; these defaults (Silbert 2001) are the only ones: a model
// config (ensemble/model_config.cpp) takes every key it does not give from here.
struct ContactParams {
  ContactLaw law = ContactLaw::hooke;
  double kn = 2e5;             // normal stiffness (Silbert 2001)
  double kt = default_kt(kn);  // tangential stiffness
  double gamma_n = 50.0;       // normal damping (rate, multiplied by m_eff)
  double gamma_t = 0.0;        // tangential damping (LAMMPS dampflag 0 => 0)
  double mu = 0.5;             // particle-particle friction coefficient
  // After projecting the history onto the tangent plane, restore its magnitude (LAMMPS
  // `pair granular`); gran/*/history projects without rescaling (the default).
  bool rescale_history = false;
};

// The geometry and kinematics of one touching pair (or particle-wall contact), in the
// variables of LAMMPS' kernels: del = r_i - r_j (for a wall: from the contact point to the
// centre), vr = v_i - v_j, wsum = R_i w_i + R_j w_j (for a wall R_i w_i).
struct ContactInput {
  double delx, dely, delz, rsq;
  double radsum;                       // R_i + R_j (for a wall: R_i)
  double hertz_a, hertz_b, hertz_den;  // R_eff = a b / den: R_i R_j/(R_i+R_j), wall R_i 1/1
  double vr1, vr2, vr3;
  double ws1, ws2, ws3;
  double meff;
  double mu;
};

// Force on i (on j it is minus this) and tor: the torque on i is -R_i * tor, on j -R_j *
// tor (the same sign for both, as in LAMMPS).
struct ContactOutput {
  double fx, fy, fz;
  double tor1, tor2, tor3;
  double ccel;           // normal force on i is del * ccel
  double r;              // |del|
  double fs1, fs2, fs3;  // tangential force on i
};

// One contact; `shear` is the history (s), updated in place. `update_history` is false in
// the setup force call, as in LAMMPS. The Hertz factor sqrt(delta R_eff) multiplies every
// force term (LAMMPS' convention; sqrt(delta)/2 for two unit spheres).
// The kernel with the history switches fixed at compile time (a loop over a block of pairs
// then has no branch: Simulation::pair_rows); Rescale is p.rescale_history.
// always_inline: core/kernels_avx512.cpp must hold no out-of-line copy of it.
template <ContactLaw Law, bool Update, bool Rescale>
[[gnu::always_inline]] inline ContactOutput contact_force_fixed(const ContactParams& p,
                                                                const ContactInput& c,
                                                                double& shear0, double& shear1,
                                                                double& shear2, double dt) {
  const double r = std::sqrt(c.rsq);
  const double rinv = 1.0 / r;
  const double rsqinv = 1.0 / c.rsq;

  // normal and tangential relative velocity
  const double vnnr = c.vr1 * c.delx + c.vr2 * c.dely + c.vr3 * c.delz;
  const double vn1 = c.delx * vnnr * rsqinv;
  const double vn2 = c.dely * vnnr * rsqinv;
  const double vn3 = c.delz * vnnr * rsqinv;
  const double vt1 = c.vr1 - vn1;
  const double vt2 = c.vr2 - vn2;
  const double vt3 = c.vr3 - vn3;
  const double wr1 = c.ws1 * rinv;
  const double wr2 = c.ws2 * rinv;
  const double wr3 = c.ws3 * rinv;

  // normal force: spring + damping on the normal velocity
  const double damp = c.meff * p.gamma_n * vnnr * rsqinv;
  double ccel = p.kn * (c.radsum - r) * rinv - damp;
  double polyhertz = 1.0;
  if constexpr (Law == ContactLaw::hertz) {
    polyhertz = std::sqrt((c.radsum - r) * c.hertz_a * c.hertz_b / c.hertz_den);
    ccel *= polyhertz;
  }

  // velocity of the contact point, v_tr = v_t - (R_i w_i + R_j w_j) x n
  const double vtr1 = vt1 - (c.delz * wr2 - c.dely * wr3);
  const double vtr2 = vt2 - (c.delx * wr3 - c.delz * wr1);
  const double vtr3 = vt3 - (c.dely * wr1 - c.delx * wr2);

  // the history in registers (a loop over a block of pairs keeps it in vector lanes)
  double sh0 = shear0, sh1 = shear1, sh2 = shear2;
  if constexpr (Update) {
    sh0 += vtr1 * dt;
    sh1 += vtr2 * dt;
    sh2 += vtr3 * dt;
  }
  // |s| before the projection; only whether it is zero is used (sqrt(x) == 0 iff x == 0),
  // so the square root is skipped
  const double shrmag_sq = sh0 * sh0 + sh1 * sh1 + sh2 * sh2;

  // project the history onto the current tangent plane (no rescaling: gran/*/history)
  const double rsht = (sh0 * c.delx + sh1 * c.dely + sh2 * c.delz) * rsqinv;
  if constexpr (Update) {
    sh0 -= rsht * c.delx;
    sh1 -= rsht * c.dely;
    sh2 -= rsht * c.delz;
    if constexpr (Rescale) {
      const double prj = std::sqrt(sh0 * sh0 + sh1 * sh1 + sh2 * sh2);
      const double scale = prj > 0 ? std::sqrt(shrmag_sq) / prj : 0.0;
      sh0 *= scale;
      sh1 *= scale;
      sh2 *= scale;
    }
  }

  const double mgt = c.meff * p.gamma_t;
  double fs1 = -polyhertz * (p.kt * sh0 + mgt * vtr1);
  double fs2 = -polyhertz * (p.kt * sh1 + mgt * vtr2);
  double fs3 = -polyhertz * (p.kt * sh2 + mgt * vtr3);

  // Coulomb limit: scale F_t to mu |F_n| and set s consistently. Written with selects, not
  // branches, so that a loop over a block of contacts vectorises (Simulation::pair_rows); the
  // values are those of the branches (the ratio of a lane that does not slip is not used).
  const double fs = std::sqrt(fs1 * fs1 + fs2 * fs2 + fs3 * fs3);
  const double fn = c.mu * std::fabs(ccel * r);
  const bool slip = fs > fn;
  const bool slip_history = slip & (shrmag_sq != 0.0);
  const double ratio = fn / fs;
  const double a1 = mgt * vtr1 / p.kt, a2 = mgt * vtr2 / p.kt, a3 = mgt * vtr3 / p.kt;
  const double sc0 = ratio * (sh0 + a1) - a1;
  const double sc1 = ratio * (sh1 + a2) - a2;
  const double sc2 = ratio * (sh2 + a3) - a3;
  sh0 = slip_history ? sc0 : sh0;
  sh1 = slip_history ? sc1 : sh1;
  sh2 = slip_history ? sc2 : sh2;
  fs1 = slip ? (slip_history ? fs1 * ratio : 0.0) : fs1;
  fs2 = slip ? (slip_history ? fs2 * ratio : 0.0) : fs2;
  fs3 = slip ? (slip_history ? fs3 * ratio : 0.0) : fs3;

  shear0 = sh0;
  shear1 = sh1;
  shear2 = sh2;

  ContactOutput out;
  out.fx = c.delx * ccel + fs1;
  out.fy = c.dely * ccel + fs2;
  out.fz = c.delz * ccel + fs3;
  out.tor1 = rinv * (c.dely * fs3 - c.delz * fs2);
  out.tor2 = rinv * (c.delz * fs1 - c.delx * fs3);
  out.tor3 = rinv * (c.delx * fs2 - c.dely * fs1);
  out.ccel = ccel;
  out.r = r;
  out.fs1 = fs1;
  out.fs2 = fs2;
  out.fs3 = fs3;
  return out;
}

template <ContactLaw Law>
inline ContactOutput contact_force(const ContactParams& p, const ContactInput& c, double* shear,
                                   bool update_history, double dt) {
  double& s0 = shear[0];
  double& s1 = shear[1];
  double& s2 = shear[2];
  if (!update_history) return contact_force_fixed<Law, false, false>(p, c, s0, s1, s2, dt);
  return p.rescale_history ? contact_force_fixed<Law, true, true>(p, c, s0, s1, s2, dt)
                           : contact_force_fixed<Law, true, false>(p, c, s0, s1, s2, dt);
}

// The shear history that gives the tangential force `ft` (on i) at overlap `delta` on a
// contact at rest: the inverse of F_t = -h (k_t s + m_eff gamma_t v_tr) with v_tr = 0 and
// h = 1 (Hooke) or sqrt(delta R_eff) (Hertz, the kernel's polyhertz). Exact wherever
// gamma_t = 0 (Silbert; LAMMPS dampflag 0) or the contact does not slip; the Coulomb cap
// |F_t| <= mu |F_n| holds for the result because it held for ft.
inline void shear_from_tangential_force(const ContactParams& p, double delta, double r_eff,
                                        const double ft[3], double s[3]) {
  double h = 1.0;
  if (p.law == ContactLaw::hertz) h = std::sqrt(delta * r_eff);
  const double k = h * p.kt;
  for (int a = 0; a < 3; ++a) s[a] = k > 0 ? -ft[a] / k : 0.0;
}

// Smallest number of steps per binary contact time allowed by validation: the undamped
// Hooke collision of the lightest pair lasts pi sqrt(m_eff / k_n).
inline double contact_time(const ContactParams& p, double m_eff) {
  const double w0sq = p.kn / m_eff;
  const double beta = 0.5 * p.gamma_n;
  const double wsq = w0sq - beta * beta;
  return wsq > 0 ? M_PI / std::sqrt(wsq) : M_PI / std::sqrt(w0sq);
}

}  // namespace forceline::core
