#pragma once
// Running LAMMPS itself from the tests (issue 2, "Against LAMMPS itself"): one small run is
// described once (config, particles, steps, dump interval), written as a LAMMPS input with
// the settings of SPEC section 2 "Matching LAMMPS", run with `lmp` in a fresh temporary
// folder, and run again here; both give frames of x, v, omega, f, torque sorted by id.
// Where `lmp` is not on PATH a test skips with a visible message, unless
// FORCELINE_REQUIRE_LAMMPS=1 (set by .ci/run), where the skip is a failure.
#include <doctest/doctest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/simulation.hpp"
#include "interop/lammps_contact_line.hpp"
#include "interop/lammps_dump.hpp"

namespace forceline::test::lammps {

// The executable `lmp` on PATH, or "" when there is none.
inline std::string find_lmp() {
  const char* path = std::getenv("PATH");
  if (!path) return "";
  std::stringstream ss(path);
  std::string dir;
  while (std::getline(ss, dir, ':')) {
    if (dir.empty()) continue;
    const std::string exe = dir + "/lmp";
    if (::access(exe.c_str(), X_OK) == 0 && std::filesystem::is_regular_file(exe)) return exe;
  }
  return "";
}

inline bool lammps_required() {
  const char* e = std::getenv("FORCELINE_REQUIRE_LAMMPS");
  return e && std::string(e) == "1";
}

// The path of lmp; where it is missing, reports the skip (or fails when it is required) and
// returns "". Tests return at once on "".
inline std::string lmp_or_skip() {
  const std::string lmp = find_lmp();
  if (lmp.empty()) {
    if (lammps_required()) FAIL("lmp not found on PATH but FORCELINE_REQUIRE_LAMMPS=1");
    MESSAGE("SKIPPED: lmp not found (install the Debian package lammps)");
  }
  return lmp;
}

// One run, described once for both codes. Walls must be planes (fix wall/gran xplane|
// yplane|zplane); gravity must be zero or along -z (fix gravity g vector 0 0 -1, which is
// exact: LAMMPS normalises the direction vector).
struct Run {
  core::SimulationConfig config;
  core::Particles particles;
  std::int64_t steps = 0;
  std::int64_t every = 1;  // dump interval
  bool newton = false;
};

// Quantity groups compared, each a 3-vector per particle.
enum Quantity { kPosition, kVelocity, kOmega, kForce, kTorque, kQuantities };
inline const char* quantity_name(int q) {
  static const char* names[] = {"x", "v", "omega", "f", "torque"};
  return names[q];
}

// One snapshot, particles sorted by id; q[3 * quantity + axis][particle].
struct Frame {
  std::int64_t step = 0;
  std::vector<std::int64_t> id;
  std::array<std::vector<double>, 3 * kQuantities> q;
};

// %.17g: every double written is read back exactly by LAMMPS (strtod rounds correctly).
inline std::string exact(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

inline std::string data_file(const Run& run) {
  const core::Particles& p = run.particles;
  const core::Box& b = run.config.box;
  std::ostringstream d;
  d << "forceline test input\n\n" << p.size() << " atoms\n1 atom types\n\n";
  const char* ax[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a)
    d << exact(b.lo[a]) << ' ' << exact(b.hi[a]) << ' ' << ax[a] << "lo " << ax[a] << "hi\n";
  // sphere: id type diameter density x y z; the mass is set exactly afterwards
  d << "\nAtoms # sphere\n\n";
  for (std::size_t i = 0; i < p.size(); ++i)
    d << p.id[i] << " 1 " << exact(2 * p.radius[i]) << " 1 " << exact(p.x[i]) << ' '
      << exact(p.y[i]) << ' ' << exact(p.z[i]) << '\n';
  d << "\nVelocities\n\n";
  for (std::size_t i = 0; i < p.size(); ++i)
    d << p.id[i] << ' ' << exact(p.vx[i]) << ' ' << exact(p.vy[i]) << ' ' << exact(p.vz[i]) << ' '
      << exact(p.wx[i]) << ' ' << exact(p.wy[i]) << ' ' << exact(p.wz[i]) << '\n';
  return d.str();
}

// The LAMMPS input of SPEC section 2 "Matching LAMMPS".
inline std::string input_script(const Run& run) {
  const core::SimulationConfig& c = run.config;
  const core::ContactParams& k = c.contact;
  const core::Box& b = c.box;
  std::ostringstream s;
  s << "units lj\natom_style sphere\natom_modify map array sort 0 0\n"
    << "boundary " << (b.periodic[0] ? 'p' : 'f') << ' ' << (b.periodic[1] ? 'p' : 'f') << ' '
    << (b.periodic[2] ? 'p' : 'f') << '\n'
    << "newton " << (run.newton ? "on" : "off") << "\ncomm_modify vel yes\n"
    << "read_data data.in\n";
  for (std::size_t i = 0; i < run.particles.size(); ++i)
    s << "set atom " << run.particles.id[i] << " mass " << exact(run.particles.mass[i]) << '\n';
  s << interop::gran_pair_lines(k) << "neighbor " << exact(c.skin)
    << " bin\nneigh_modify delay 0 every 1 check yes\n"
    << "timestep " << exact(c.dt) << '\n'
    << "fix 1 all nve/sphere\n";
  // forceline adds gravity, then the walls: the fixes in that order
  if (c.gravity[0] != 0.0 || c.gravity[1] != 0.0 || c.gravity[2] > 0.0)
    throw std::invalid_argument("lammps::input_script: gravity must be along -z");
  if (c.gravity[2] != 0.0) s << "fix 2 all gravity " << exact(-c.gravity[2]) << " vector 0 0 -1\n";
  for (std::size_t w = 0; w < c.walls.size(); ++w) {
    const core::Wall& wall = c.walls[w];
    if (wall.kind != core::WallKind::plane || wall.velocity != 0.0)
      throw std::invalid_argument("lammps::input_script: only fixed planar walls");
    s << "fix w" << w << " all wall/gran " << interop::gran_model_words(k, wall.mu) << ' '
      << "xyz"[wall.axis] << "plane " << exact(wall.position) << " NULL\n";
  }
  s << "dump 1 all custom " << run.every
    << " dump.out id type x y z vx vy vz omegax omegay omegaz radius mass fx fy fz tqx tqy "
       "tqz\n"
    << "dump_modify 1 sort id format float %.17g\n"
    // one run command: every run repeats the setup force call, which skips the history
    // update
    << "run " << run.steps << '\n';
  return s.str();
}

// A fresh folder under the system temporary directory, removed when the run succeeded
// (kept, and named, under FORCELINE_KEEP_LAMMPS=1, to look at LAMMPS' inputs and logs).
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "forceline-lammps-XXXXXX");
    if (!::mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed for " + tmpl);
    path_ = tmpl;
    const char* k = std::getenv("FORCELINE_KEEP_LAMMPS");
    if (k && std::string(k) == "1") {
      keep_ = true;
      MESSAGE("LAMMPS folder kept: " << path_);
    }
  }
  ~TempDir() {
    if (!keep_) {
      std::error_code ec;
      std::filesystem::remove_all(path_, ec);
    }
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  void keep() { keep_ = true; }

 private:
  std::string path_;
  bool keep_ = false;
};

inline std::string tail_of_file(const std::string& path, std::size_t chars) {
  std::ifstream in(path);
  std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return s.size() > chars ? s.substr(s.size() - chars) : s;
}

inline Frame frame_from_dump(const interop::DumpFrame& f, const std::string& file) {
  static const char* cols[3 * kQuantities] = {"x",  "y",      "z",      "vx",     "vy",
                                              "vz", "omegax", "omegay", "omegaz", "fx",
                                              "fy", "fz",     "tqx",    "tqy",    "tqz"};
  const auto& ids = f.require("id", file);
  std::vector<std::size_t> order(ids.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return ids[a] < ids[b]; });
  Frame out;
  out.step = f.timestep;
  for (auto k : order) out.id.push_back(static_cast<std::int64_t>(ids[k]));
  for (int c = 0; c < 3 * kQuantities; ++c) {
    const auto& v = f.require(cols[c], file);
    for (auto k : order) out.q[c].push_back(v[k]);
  }
  return out;
}

// Runs `lmp -in INPUT` in `dir` (log in dir/log.lammps); throws with the end of LAMMPS' log,
// keeping the folder, when it fails.
inline void run_lmp(const std::string& lmp, TempDir& dir, const std::string& input) {
  const std::string cmd = "cd '" + dir.path() + "' && OMP_NUM_THREADS=1 '" + lmp + "' -in '" +
                          input + "' -log log.lammps -screen none -echo log > stdout.txt 2>&1";
  const int rc = std::system(cmd.c_str());
  if (rc != 0) {
    dir.keep();
    throw std::runtime_error("lmp failed (status " + std::to_string(rc) + ") in " + dir.path() +
                             ":\n" + tail_of_file(dir.path() + "/log.lammps", 1500));
  }
}

// Runs LAMMPS on the run's input; throws with the end of LAMMPS' log when it fails.
inline std::vector<Frame> run_lammps(const Run& run, const std::string& lmp) {
  TempDir dir;
  {
    std::ofstream(dir.path() + "/data.in") << data_file(run);
    std::ofstream(dir.path() + "/in.test") << input_script(run);
  }
  run_lmp(lmp, dir, "in.test");
  const std::string dump = dir.path() + "/dump.out";
  std::vector<Frame> frames;
  for (const auto& f : interop::read_dump(dump)) frames.push_back(frame_from_dump(f, dump));
  return frames;
}

inline Frame frame_from_particles(const core::Particles& p, std::int64_t step) {
  std::vector<std::size_t> order(p.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return p.id[a] < p.id[b]; });
  const std::vector<double>* f[3 * kQuantities] = {&p.x,  &p.y,  &p.z,  &p.vx, &p.vy,
                                                   &p.vz, &p.wx, &p.wy, &p.wz, &p.fx,
                                                   &p.fy, &p.fz, &p.tx, &p.ty, &p.tz};
  Frame out;
  out.step = step;
  for (auto k : order) out.id.push_back(p.id[k]);
  for (int c = 0; c < 3 * kQuantities; ++c)
    for (auto k : order) out.q[c].push_back((*f[c])[k]);
  return out;
}

// The same run here: setup() (LAMMPS' setup force call, dumped at step 0), then step().
inline std::vector<Frame> run_forceline(const Run& run) {
  core::Simulation sim(run.config, run.particles);
  sim.setup();
  std::vector<Frame> frames{frame_from_particles(sim.particles(), 0)};
  for (std::int64_t s = 1; s <= run.steps; ++s) {
    sim.step();
    if (s % run.every == 0) frames.push_back(frame_from_particles(sim.particles(), s));
  }
  return frames;
}

// Per snapshot and quantity, the largest difference over particles and components; and each
// quantity's scale, the largest |value| of the reference over the whole run. Positions on a
// periodic axis are compared modulo the period (the codes may wrap at different moments).
struct Difference {
  std::vector<std::int64_t> step;
  std::vector<std::array<double, kQuantities>> diff;
  std::array<double, kQuantities> scale{};

  double max_relative(int q) const {
    double m = 0;
    for (const auto& d : diff) m = std::max(m, d[q]);
    if (scale[q] == 0.0) return m == 0.0 ? 0.0 : INFINITY;
    return m / scale[q];
  }
};

inline Difference compare(const std::vector<Frame>& a, const std::vector<Frame>& ref,
                          const core::Box& box) {
  Difference d;
  REQUIRE(a.size() == ref.size());
  for (std::size_t f = 0; f < ref.size(); ++f) {
    REQUIRE(a[f].step == ref[f].step);
    REQUIRE(a[f].id == ref[f].id);
    std::array<double, kQuantities> m{};
    for (int c = 0; c < 3 * kQuantities; ++c) {
      const int q = c / 3, axis = c % 3;
      for (std::size_t i = 0; i < ref[f].id.size(); ++i) {
        double e = a[f].q[c][i] - ref[f].q[c][i];
        if (q == kPosition && box.periodic[axis])
          e -= box.length(axis) * std::round(e / box.length(axis));
        // NaN propagates as a failure: max(NaN) would be lost, so make it infinite
        m[q] = std::max(m[q], std::isnan(e) ? INFINITY : std::fabs(e));
        d.scale[q] = std::max(d.scale[q], std::fabs(ref[f].q[c][i]));
      }
    }
    d.step.push_back(ref[f].step);
    d.diff.push_back(m);
  }
  return d;
}

// "x 1.2e-16  v 3.4e-15 ..." (maximum over the run, relative to each quantity's scale).
inline std::string relative_summary(const Difference& d) {
  std::string s;
  char buf[64];
  for (int q = 0; q < kQuantities; ++q) {
    std::snprintf(buf, sizeof buf, "%s%s %.2e", q ? "  " : "", quantity_name(q), d.max_relative(q));
    s += buf;
  }
  return s;
}

}  // namespace forceline::test::lammps
