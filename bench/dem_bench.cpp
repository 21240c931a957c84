// Side-by-side benchmark of forceline and LAMMPS (issue 7): the same settled states, the
// same contact model (Silbert 2001 Hooke with history), time step, skin and neighbour
// settings in both codes, timed back to back in one run. Prints a table and writes JSON.
//
// Cases: (1) settled polydisperse bed, periodic 20 x 20, frictional floor; (2) the same bed
// tiled 3 x 3 (60 x 60); (3) rain at solid fraction 0.01 onto a bumpy base;
// (4) a dense 2-D monolayer silo. Thread scaling on case 2, and 1 vs 2 realisations (LAMMPS:
// 1 vs 2 lmp processes side by side).
//
// Usage: dem_bench [--quick] [--out FILE] [--steps N] [--repeat R] [--cases 1,2,4]
//                  [--cache DIR] [--work DIR] [--no-lammps] [--no-scaling] [--guard]
//                  [--cpu N]
// --guard: only the cost of the blow-up guard (issue 9), case 1 with it on and off.
// --cpu N: the CPU that the one-thread, one-rank runs of both codes are pinned to (default
// 0; -1: not pinned). Before the cases and after the scaling checks the same work is timed
// on each CPU in turn (`cpu_probe` in the JSON).
#include <pthread.h>
#include <sched.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "core/bumpy_wall.hpp"
#include "core/depositor.hpp"
#include "core/lattice.hpp"
#include "core/simulation.hpp"
#include "interop/lammps_contact_line.hpp"
#include "interop/lammps_dump.hpp"

namespace fc = forceline::core;
using json = nlohmann::json;

namespace {

bool lammps_failed = false;  // keep the work folder for a look

struct Options {
  bool quick = false;
  bool lammps = true;
  bool scaling = true;
  bool guard = false;  // only the guard's cost
  std::string out = "bench/results.json";
  std::string cache = "bench-cache";
  std::string work = "";
  std::int64_t steps = 0;  // 0: per-case default
  int repeat = 3;
  // the CPU that every one-thread, one-rank run of both codes is pinned to (-1: none), so
  // that the two codes are timed on the same core of a host whose cores differ
  int cpu = 0;
  std::vector<int> cases{1, 2, 3, 4};
};

// A benchmark state: particles, the run configuration, and how LAMMPS sees it.
struct State {
  std::string name;
  fc::SimulationConfig cfg;
  fc::Particles p;
  bool planar = false;   // 2-D silo: held at y = 0
  double settle_ke = 0;  // KE per mobile particle when the state was written
  std::int64_t settle_steps = 0;
};

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Pins the calling thread to one CPU; false where that fails (no such CPU).
bool pin_self(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  return pthread_setaffinity_np(pthread_self(), sizeof set, &set) == 0;
}

// The calling thread pinned to `cpu` while this lives (nothing where cpu < 0), then given
// back the CPUs it had. What the thread starts meanwhile inherits the pin: the programs
// (lmp, through std::system) and the threads (a realisation's std::thread). OpenMP's worker
// threads would too, but a run at one thread starts none; the multi-thread runs are timed
// outside any pin, so their workers get every CPU.
class PinnedToCpu {
 public:
  explicit PinnedToCpu(int cpu) {
    // not pinned where the CPUs it had cannot be read: they could not be given back
    if (cpu < 0 || pthread_getaffinity_np(pthread_self(), sizeof before_, &before_) != 0) return;
    pinned_ = pin_self(cpu);
  }
  ~PinnedToCpu() {
    if (pinned_) pthread_setaffinity_np(pthread_self(), sizeof before_, &before_);
  }
  PinnedToCpu(const PinnedToCpu&) = delete;
  PinnedToCpu& operator=(const PinnedToCpu&) = delete;
  bool pinned() const { return pinned_; }

 private:
  cpu_set_t before_{};
  bool pinned_ = false;
};

// Round trip of one cache line between CPUs 0 and 1 (two pinned threads take turns writing
// it), in ns; -1 where there are not two CPUs to pin to. On a VM whose two cores the host
// places on one L3 or on two (a different CCD), this tells which; the two-thread check on
// case 2 follows it (docs/PERFORMANCE.md, "Thread scaling").
double core_round_trip_ns() {
  if (std::thread::hardware_concurrency() < 2) return -1;
  alignas(64) std::atomic<int> turn{0};
  constexpr int kTrips = 200000;
  std::atomic<bool> pinned{true};
  std::thread other([&] {
    if (!pin_self(1)) pinned = false;
    for (int i = 0; i < kTrips; ++i) {
      while (turn.load(std::memory_order_acquire) != 1) {
      }
      turn.store(0, std::memory_order_release);
    }
  });
  double t = 0;
  {
    const PinnedToCpu pin(0);  // then back on the CPUs it had, for the threads it starts later
    if (!pin.pinned()) pinned = false;
    const double t0 = now_s();
    for (int i = 0; i < kTrips; ++i) {
      turn.store(1, std::memory_order_release);
      while (turn.load(std::memory_order_acquire) != 0) {
      }
    }
    t = now_s() - t0;
  }
  other.join();
  return pinned ? 1e9 * t / kTrips : -1;
}

std::string exact(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

std::string shell_out(const std::string& cmd) {
  std::string s;
  if (FILE* f = ::popen(cmd.c_str(), "r")) {
    char buf[512];
    while (std::fgets(buf, sizeof buf, f)) s += buf;
    ::pclose(f);
  }
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

bool have_program(const std::string& name) {
  return !shell_out("command -v " + name + " 2>/dev/null").empty();
}

// Silbert 2001 Hooke parameters, dt 1e-4, skin 0.1 (SPEC section 2).
fc::SimulationConfig silbert_config() {
  fc::SimulationConfig c;  // its defaults are Silbert 2001 Hooke, dt 1e-4, skin 0.1
  c.gravity = {0, 0, -1};
  return c;
}

fc::Wall plane(const char* name, int axis, double pos) {
  fc::Wall w;
  w.kind = fc::WallKind::plane;
  w.name = name;
  w.axis = axis;
  w.position = pos;
  w.mu = 0.5;
  return w;
}

// Bed: periodic L x L, floor at z = 0, box up to H.
fc::SimulationConfig bed_config(double L, double H) {
  fc::SimulationConfig c = silbert_config();
  c.box.lo = {0, 0, 0};
  c.box.hi = {L, L, H};
  c.box.periodic = {true, true, false};
  c.walls = {plane("floor", 2, 0.0)};
  return c;
}

// Silo: walls x = +-W/2, floor z = 0; y is a thin slab (grains held at y = 0).
fc::SimulationConfig silo_config(double W, double H) {
  fc::SimulationConfig c = silbert_config();
  c.box.lo = {-0.5 * W, -1, 0};
  c.box.hi = {0.5 * W, 1, H};
  c.box.periodic = {false, false, false};
  c.walls = {plane("left", 0, -0.5 * W), plane("right", 0, 0.5 * W), plane("floor", 2, 0.0)};
  return c;
}

double max_z(const fc::Particles& p) {
  double m = 0;
  for (std::size_t i = 0; i < p.size(); ++i) m = std::max(m, p.z[i] + p.radius[i]);
  return m;
}

// Drops a lattice under gravity and quenches it until the kinetic energy per particle is
// below ke_target (or max_steps). The quench (v and w zeroed every 50 steps once the grains
// have landed; the KE is measured before each) only prepares the state: it stops surface
// grains rolling, which Silbert's gamma_t = 0 never damps. Both codes then start from the
// written positions with no contact history.
std::int64_t settle(fc::SimulationConfig cfg, fc::Particles& p, double fall_time, double ke_target,
                    std::int64_t max_steps, double& ke_out, bool verbose) {
  cfg.threads = 1;
  fc::Simulation sim(cfg, std::move(p));
  sim.setup();
  const std::int64_t chunk = 50;
  const auto fall_steps = static_cast<std::int64_t>(fall_time / cfg.dt);
  double ke = 0;
  std::int64_t s = 0;
  const double t0 = now_s();
  while (s < max_steps) {
    sim.run(chunk);
    s += chunk;
    ke = sim.kinetic_energy() / static_cast<double>(std::max<std::size_t>(1, sim.mobile_count()));
    if (s < fall_steps) continue;
    if (ke < ke_target) break;
    auto& q = sim.particles();
    for (std::size_t i = 0; i < q.size(); ++i) {
      q.vx[i] = 0, q.vy[i] = 0, q.vz[i] = 0;
      q.wx[i] = 0, q.wy[i] = 0, q.wz[i] = 0;
    }
    if (verbose && s % 10000 == 0)
      std::fprintf(stderr, "  settle step %lld: KE/particle %.3g (%.0f s)\n",
                   static_cast<long long>(s), ke, now_s() - t0);
  }
  ke_out = ke;
  p = sim.particles();
  return s;
}

// Polydisperse jittered lattice rescaled horizontally to fill an nx*sx by ny*sy footprint.
fc::Particles lattice(std::array<int, 3> n, double spacing, double sx, std::uint64_t seed,
                      double vz) {
  fc::LatticeSpec spec;
  spec.n = n;
  spec.spacing = spacing;
  spec.d_min = 0.8;
  spec.d_max = 1.2;
  spec.jitter = 0.004;
  spec.seed = seed;
  fc::Particles p = fc::make_lattice(spec);
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.x[i] *= sx / spacing;
    p.y[i] *= sx / spacing;
    p.vz[i] = vz;
  }
  return p;
}

std::string cache_path(const Options& o, const std::string& key) {
  std::filesystem::create_directories(o.cache);
  return o.cache + "/" + key + ".dump";
}

// Reads a cached settled state, or makes it and caches it.
bool load_cached(const Options& o, const std::string& key, fc::Particles& p, double& ke) {
  if (o.quick) return false;
  const std::string path = cache_path(o, key);
  if (!std::filesystem::exists(path)) return false;
  const auto frames = forceline::interop::read_dump(path);
  if (frames.empty()) return false;
  p = forceline::interop::particles_from_frame(frames.back(), path);
  ke = static_cast<double>(frames.back().timestep) * 1e-20;  // KE stored in the timestep
  return true;
}

void store_cached(const Options& o, const std::string& key, const fc::Particles& p,
                  const fc::Box& box, double ke) {
  if (o.quick) return;
  // the timestep field carries KE * 1e20 so the cache documents how settled it was
  forceline::interop::write_dump_file(cache_path(o, key), p, box,
                                      static_cast<std::int64_t>(std::min(ke * 1e20, 9e18)));
}

// Case 1: ~6000 polydisperse spheres, periodic 20 x 20 (16 x 16 sites a layer, 24 layers).
State settled_bed(const Options& o) {
  const int nxy = o.quick ? 8 : 16, nz = o.quick ? 4 : 24;
  const double L = 1.25 * nxy;
  State s;
  s.name = "bed";
  const std::string key = "bed_L" + std::to_string(nxy) + "x" + std::to_string(nz) + "_s1";
  if (!load_cached(o, key, s.p, s.settle_ke)) {
    fc::Particles p = lattice({nxy, nxy, nz}, 1.21, 1.25, 1, -3.0);
    const double h = max_z(p);
    const double fall = -3.0 + std::sqrt(9.0 + 2 * h) + 1.0;
    std::fprintf(stderr, "settling bed of %zu spheres (cached in %s)\n", p.size(), o.cache.c_str());
    s.settle_steps = settle(bed_config(L, h + 2), p, o.quick ? 0.01 : fall, 1e-8,
                            o.quick ? 300 : 250000, s.settle_ke, !o.quick);
    store_cached(o, key, p, bed_config(L, max_z(p) + 2).box, s.settle_ke);
    s.p = std::move(p);
  }
  s.cfg = bed_config(L, max_z(s.p) + 2.0);
  return s;
}

// Case 2: the settled bed tiled k x k (a periodic settled state tiles into one).
State tiled_bed(const State& bed, int k) {
  State s;
  s.name = "bed_tiled";
  const double L = bed.cfg.box.length(0);
  const std::size_t n = bed.p.size();
  s.p.reserve(n * static_cast<std::size_t>(k * k));
  std::int64_t id = 1;
  for (int a = 0; a < k; ++a)
    for (int b = 0; b < k; ++b)
      for (std::size_t i = 0; i < n; ++i) {
        const std::size_t q = s.p.add(id++, bed.p.x[i] + a * L, bed.p.y[i] + b * L, bed.p.z[i],
                                      bed.p.radius[i], bed.p.mass[i]);
        s.p.vx[q] = bed.p.vx[i], s.p.vy[q] = bed.p.vy[i], s.p.vz[q] = bed.p.vz[i];
        s.p.wx[q] = bed.p.wx[i], s.p.wy[q] = bed.p.wy[i], s.p.wz[q] = bed.p.wz[i];
      }
  s.cfg = bed_config(k * L, bed.cfg.box.hi[2]);
  s.settle_ke = bed.settle_ke;
  return s;
}

// Case 4: dense 2-D monolayer silo, W = 40, ~3000 grains (32 columns x 94 rows).
State settled_silo(const Options& o) {
  const int nx = o.quick ? 8 : 32, nz = o.quick ? 8 : 94;
  const double W = 1.25 * nx;
  State s;
  s.name = "silo2d";
  s.planar = true;
  const std::string key = "silo_W" + std::to_string(nx) + "x" + std::to_string(nz) + "_s2";
  auto make_planar = [&](fc::Particles& p) {
    for (std::size_t i = 0; i < p.size(); ++i) {
      p.y[i] = 0, p.vy[i] = 0, p.wx[i] = 0, p.wz[i] = 0;
      p.flags[i] |= fc::kPlanar;
    }
  };
  if (!load_cached(o, key, s.p, s.settle_ke)) {
    fc::Particles p = lattice({nx, 1, nz}, 1.21, 1.25, 2, -5.0);
    for (std::size_t i = 0; i < p.size(); ++i) p.x[i] -= 0.5 * W;
    make_planar(p);
    const double h = max_z(p);
    const double fall = -5.0 + std::sqrt(25.0 + 2 * h) + 2.0;
    std::fprintf(stderr, "settling 2-D silo of %zu grains\n", p.size());
    s.settle_steps = settle(silo_config(W, h + 2), p, o.quick ? 0.01 : fall, 1e-8,
                            o.quick ? 300 : 300000, s.settle_ke, !o.quick);
    store_cached(o, key, p, silo_config(W, max_z(p) + 2).box, s.settle_ke);
    s.p = std::move(p);
  }
  make_planar(s.p);
  s.cfg = silo_config(W, max_z(s.p) + 2.0);
  return s;
}

// Case 3: rain onto a bumpy base. A periodic 20 x 20 box; a base of frozen d = 1 spheres
// (core::add_bumpy_base, tops at z = 1); the deposition region z in [3, 3 + h] filled once
// at solid fraction 0.01 by core::Depositor and released at rest; forceline runs it for
// `pre` time units so the front has landed and the rest is falling. Both codes then time
// the same steps from that state (no insertion inside the timed window: LAMMPS' fix pour
// would place different grains).
State rained_bed(const Options& o) {
  const double L = o.quick ? 10 : 20, h = o.quick ? 20 : 400, pre = o.quick ? 0.05 : 3.0;
  fc::SimulationConfig cfg = silbert_config();
  cfg.box.lo = {0, 0, 0};
  cfg.box.hi = {L, L, 3 + h + 2};
  cfg.box.periodic = {true, true, false};
  fc::Particles base;
  std::int64_t next_id = 1;
  // [0, L] is the whole periodic y: the rows tile it (no seam for grains to fall through)
  fc::add_bumpy_base(base, 1.0, 0, L, 0, L, 0, false, next_id, 1.0, 2, /*wrap_y=*/true);
  fc::DepositionSpec spec;
  spec.region.lo = {0, 0, 3};
  spec.region.hi = {L, L, 3 + h};
  spec.solid_fraction = 0.01;
  spec.count = 1 << 30;
  fc::Depositor dep(spec, 3);
  dep.set_next_id(next_id);
  fc::Simulation sim(cfg, std::move(base));
  dep.step(sim);
  sim.run(static_cast<std::int64_t>(pre / cfg.dt));
  State s;
  s.name = "rain";
  s.p = sim.particles();
  s.cfg = cfg;
  s.settle_ke = sim.kinetic_energy() / static_cast<double>(sim.mobile_count());
  return s;
}

// ---------------------------------------------------------------- LAMMPS input and run

// Atoms sphere: id type diameter density x y z with density 6/pi, so that LAMMPS' mass
// (pi/6 d^3 density) is forceline's d^3 to round-off; velocities and spins from the state.
void write_lammps_data(const std::string& path, const State& s) {
  std::ofstream d(path);
  const fc::Box& b = s.cfg.box;
  int ntypes = 1;
  for (auto t : s.p.type) ntypes = std::max(ntypes, static_cast<int>(t));
  d << "forceline benchmark state " << s.name << "\n\n"
    << s.p.size() << " atoms\n"
    << ntypes << " atom types\n\n";
  const char* ax[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a)
    d << exact(b.lo[a]) << ' ' << exact(b.hi[a]) << ' ' << ax[a] << "lo " << ax[a] << "hi\n";
  d << "\nAtoms # sphere\n\n";
  for (std::size_t i = 0; i < s.p.size(); ++i)
    d << s.p.id[i] << ' ' << std::max(1, static_cast<int>(s.p.type[i])) << ' '
      << exact(2 * s.p.radius[i]) << ' ' << exact(6 / M_PI) << ' ' << exact(s.p.x[i]) << ' '
      << exact(s.p.y[i]) << ' ' << exact(s.p.z[i]) << '\n';
  d << "\nVelocities\n\n";
  for (std::size_t i = 0; i < s.p.size(); ++i)
    d << s.p.id[i] << ' ' << exact(s.p.vx[i]) << ' ' << exact(s.p.vy[i]) << ' ' << exact(s.p.vz[i])
      << ' ' << exact(s.p.wx[i]) << ' ' << exact(s.p.wy[i]) << ' ' << exact(s.p.wz[i]) << '\n';
}

std::string lammps_input(const State& s, std::int64_t steps) {
  const fc::SimulationConfig& c = s.cfg;
  const fc::ContactParams& k = c.contact;
  // the contact law as forceline holds it, every number written out (Silbert's kt is LAMMPS'
  // NULL, fc::default_kt; gamma_t = 0 is dampflag 0)
  auto model = [&](double mu) { return forceline::interop::gran_model_words(k, mu); };
  std::ostringstream in;
  in << "units lj\natom_style sphere\ndimension 3\n"
     << "boundary " << (c.box.periodic[0] ? 'p' : 'f') << ' ' << (c.box.periodic[1] ? 'p' : 'f')
     << ' ' << (c.box.periodic[2] ? 'p' : 'f') << '\n'
     << "comm_modify vel yes\n"
     << "read_data data.in\n"
     << forceline::interop::gran_pair_lines(k) << "neighbor " << exact(c.skin)
     << " bin\nneigh_modify delay 0 every 1 check yes\n"
     << "timestep " << exact(c.dt) << '\n';
  // frozen grains (bumpy base, type 2): fix freeze, so that pair gran uses m_eff = m_i
  // against them as forceline does; frozen-frozen pairs are not listed in either code
  const bool frozen = std::any_of(s.p.flags.begin(), s.p.flags.end(),
                                  [](std::uint32_t f) { return f & fc::kFrozen; });
  const char* mobile = frozen ? "mobile" : "all";
  if (frozen)
    in << "group frozen type 2\ngroup mobile type 1\nfix freeze frozen freeze\n"
       << "neigh_modify exclude type 2 2\n";
  in << "fix integrate " << mobile << " nve/sphere\n"
     << "fix grav " << mobile << " gravity 1.0 vector 0 0 -1\n";
  // walls in forceline's order; x walls of the silo as one fix (lo and hi planes)
  bool xdone = false;
  for (const fc::Wall& w : c.walls) {
    if (w.axis == 0) {
      if (xdone) continue;
      in << "fix wallx " << mobile << " wall/gran " << model(w.mu) << " xplane "
         << exact(c.box.lo[0]) << ' ' << exact(c.box.hi[0]) << '\n';
      xdone = true;
    } else {
      in << "fix wall"
         << "xyz"[w.axis] << ' ' << mobile << " wall/gran " << model(w.mu) << ' ' << "xyz"[w.axis]
         << "plane " << exact(w.position) << " NULL\n";
    }
  }
  // 2-D silo: a 3-D LAMMPS run with every grain at y = 0 and f_y held at 0; the contact
  // normals then lie in the x-z plane, so v_y, omega_x, omega_z stay exactly 0 as in
  // forceline's planar mode
  if (s.planar) in << "fix plane all setforce NULL 0.0 NULL\n";
  in << "thermo 0\nrun " << steps << '\n';
  return in.str();
}

struct LmpResult {
  bool ok = false;
  double loop_s = 0;
  int procs = 0;
  std::int64_t steps = 0, atoms = 0, builds = -1;
  double neighs_per_atom = -1;
  std::string error;
};

// Writes the data and input of a LAMMPS run of `s` into `dir`; returns the shell command
// that runs it there (log in dir/log.lammps, output in dir/lmp.out).
std::string prepare_lammps(const std::string& dir, const State& s, std::int64_t steps, int ranks) {
  std::filesystem::create_directories(dir);
  write_lammps_data(dir + "/data.in", s);
  {
    std::ofstream f(dir + "/in.bench");
    f << lammps_input(s, steps);
  }
  std::filesystem::remove(dir + "/log.lammps");
  const std::string launcher =
      ranks > 1 ? "mpirun --allow-run-as-root --bind-to none -np " + std::to_string(ranks) + " "
                : "";
  return "cd '" + dir + "' && " + launcher +
         "lmp -in in.bench -log log.lammps -screen none > lmp.out 2>&1";
}

// What the run of prepare_lammps(dir, ...) left in dir/log.lammps (rc: its exit status).
LmpResult read_lammps_log(const std::string& dir, int rc) {
  LmpResult r;
  std::ifstream log(dir + "/log.lammps");
  std::string line;
  while (std::getline(log, line)) {
    long long st = 0, at = 0;
    double t = 0;
    int pr = 0;
    if (std::sscanf(line.c_str(), "Loop time of %lf on %d procs for %lld steps with %lld atoms", &t,
                    &pr, &st, &at) == 4) {
      r.loop_s = t, r.procs = pr, r.steps = st, r.atoms = at, r.ok = true;
    }
    double a = 0;
    if (std::sscanf(line.c_str(), "Ave neighs/atom = %lf", &a) == 1) r.neighs_per_atom = a;
    long long nb = 0;
    if (std::sscanf(line.c_str(), "Neighbor list builds = %lld", &nb) == 1) r.builds = nb;
  }
  if (!r.ok) {
    std::ifstream e(dir + "/lmp.out");
    std::stringstream ss;
    ss << e.rdbuf();
    r.error = "lmp exit " + std::to_string(rc) + ": " + ss.str().substr(0, 400);
  }
  return r;
}

LmpResult run_lammps(const std::string& dir, const State& s, std::int64_t steps, int ranks) {
  const int rc = std::system(prepare_lammps(dir, s, steps, ranks).c_str());
  return read_lammps_log(dir, rc);
}

// Two one-rank LAMMPS runs of `s` at once, in dir/a and dir/b (two processes, as two
// realisations of an ensemble would be run with LAMMPS).
std::pair<LmpResult, LmpResult> run_lammps_two(const std::string& dir, const State& s,
                                               std::int64_t steps) {
  const std::string a = prepare_lammps(dir + "/a", s, steps, 1);
  const std::string b = prepare_lammps(dir + "/b", s, steps, 1);
  const int rc = std::system(("(" + a + ") & (" + b + ") & wait").c_str());
  return {read_lammps_log(dir + "/a", rc), read_lammps_log(dir + "/b", rc)};
}

// ---------------------------------------------------------------- forceline run

struct FlResult {
  double seconds = 0;
  double pairs_per_particle = 0;
  double contacts_per_particle = 0;
  std::int64_t rebuilds = 0;
  double ke_end = 0;
  fc::PhaseTimers timers;
};

FlResult run_forceline(const State& s, std::int64_t steps, int threads,
                       fc::KernelIsa kernel = fc::KernelIsa::automatic) {
  fc::SimulationConfig cfg = s.cfg;
  cfg.threads = threads;
  cfg.kernel = kernel;
  fc::Simulation sim(cfg, s.p);
  sim.setup();
  sim.timers().reset();
  const std::int64_t rb0 = sim.rebuild_count();
  const double t0 = now_s();
  sim.run(steps);
  FlResult r;
  r.seconds = now_s() - t0;
  r.timers = sim.timers();
  r.rebuilds = sim.rebuild_count() - rb0;
  const auto n = static_cast<double>(sim.particles().size());
  r.pairs_per_particle = static_cast<double>(sim.neighbors().pairs()) / n;
  sim.evaluate_contacts();
  std::size_t pc = 0;
  for (const auto& c : sim.contacts()) pc += c.j >= 0;
  r.contacts_per_particle = static_cast<double>(pc) / n;
  r.ke_end =
      sim.kinetic_energy() / static_cast<double>(std::max<std::size_t>(1, sim.mobile_count()));
  return r;
}

double ns_per(double seconds, std::size_t n, std::int64_t steps) {
  return seconds * 1e9 / (static_cast<double>(n) * static_cast<double>(steps));
}

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

struct Row {
  std::string label;
  std::size_t n = 0;
  std::int64_t steps = 0;
  double neigh = 0;
  double fl_ns = 0, lmp_ns = -1;
  double generic_ns = -1;  // the generic pair loop, where the run-time choice was another
  std::string note;
};

void print_table(const std::vector<Row>& rows) {
  std::printf("\n%-28s %8s %6s %7s %12s %12s %7s %10s %7s\n", "case", "N", "steps", "neigh/p",
              "forceline ns", "LAMMPS ns", "ratio", "generic ns", "ratio");
  for (const auto& r : rows) {
    if (r.n == 0) {
      std::printf("%-28s %s\n", r.label.c_str(), r.note.c_str());
      continue;
    }
    std::printf(
        "%-28s %8zu %6lld %7.2f %12.1f %12s %7s %10s %7s %s\n", r.label.c_str(), r.n,
        static_cast<long long>(r.steps), r.neigh, r.fl_ns,
        r.lmp_ns > 0 ? fmt("%.1f", r.lmp_ns).c_str() : "-",
        r.lmp_ns > 0 ? fmt("%.3f", r.fl_ns / r.lmp_ns).c_str() : "-",
        r.generic_ns > 0 ? fmt("%.1f", r.generic_ns).c_str() : "-",
        r.generic_ns > 0 && r.lmp_ns > 0 ? fmt("%.3f", r.generic_ns / r.lmp_ns).c_str() : "-",
        r.note.c_str());
  }
}

json timers_json(const fc::PhaseTimers& t, std::size_t n, std::int64_t steps) {
  json j;
  for (int p = 0; p < static_cast<int>(fc::Phase::count); ++p) {
    const auto ph = static_cast<fc::Phase>(p);
    j[fc::PhaseTimers::name(ph)] = ns_per(t.seconds(ph), n, steps);
  }
  return j;
}

// Times one case in both codes, back to back, best of `repeat`.
json bench_case(const Options& o, const State& s, const std::string& label, std::int64_t steps,
                int threads, int ranks, bool lammps, std::vector<Row>& rows) {
  FlResult best;
  best.seconds = std::numeric_limits<double>::infinity();
  LmpResult lbest;
  lbest.loop_s = std::numeric_limits<double>::infinity();
  std::vector<double> fl_all, lmp_all, generic_all;
  // where the run-time choice is not the generic loop, that one is timed too, in the same
  // repeats (the default build's two loops, docs/PERFORMANCE.md)
  const fc::KernelIsa kernel = fc::resolve_kernel_isa(s.cfg.kernel);
  const bool also_generic = kernel != fc::KernelIsa::generic;
  double generic_best = std::numeric_limits<double>::infinity();
  std::string dir = o.work + "/" + label;
  std::replace(dir.begin() + static_cast<std::ptrdiff_t>(o.work.size()) + 1, dir.end(), ' ', '_');
  // one thread and one rank: both codes on the same CPU. Left to the scheduler, the two can
  // land on cores of different speed: in session 27 CPU 0 ran both codes 29-37 % slower than
  // CPU 1 for minutes, and a case's best repeats of the two codes came from different cores.
  const PinnedToCpu pin(threads == 1 && ranks == 1 ? o.cpu : -1);
  for (int r = 0; r < o.repeat; ++r) {
    FlResult f = run_forceline(s, steps, threads);
    fl_all.push_back(ns_per(f.seconds, s.p.size(), steps));
    if (f.seconds < best.seconds) best = f;
    if (also_generic) {
      const FlResult g = run_forceline(s, steps, threads, fc::KernelIsa::generic);
      generic_all.push_back(ns_per(g.seconds, s.p.size(), steps));
      generic_best = std::min(generic_best, g.seconds);
    }
    if (lammps) {
      LmpResult l = run_lammps(dir, s, steps, ranks);
      if (!l.ok) {
        std::fprintf(stderr, "LAMMPS failed on %s: %s\n", label.c_str(), l.error.c_str());
        lammps = false;
        lammps_failed = true;
        lbest = l;
        continue;
      }
      lmp_all.push_back(ns_per(l.loop_s, s.p.size(), steps));
      if (l.loop_s < lbest.loop_s) lbest = l;
    }
  }
  Row row;
  row.label = label;
  row.n = s.p.size();
  row.steps = steps;
  row.neigh = best.pairs_per_particle;
  row.fl_ns = ns_per(best.seconds, s.p.size(), steps);
  if (also_generic) row.generic_ns = ns_per(generic_best, s.p.size(), steps);
  if (lbest.ok) row.lmp_ns = ns_per(lbest.loop_s, s.p.size(), steps);
  row.note = "thr=" + std::to_string(threads) + " np=" + std::to_string(ranks);
  rows.push_back(row);
  std::fprintf(stderr, "%s: forceline %.1f ns (rebuilds %lld)%s\n%s", label.c_str(), row.fl_ns,
               static_cast<long long>(best.rebuilds),
               lbest.ok ? (", LAMMPS " + fmt("%.1f ns", row.lmp_ns)).c_str() : "",
               best.timers.table().c_str());
  json j{{"case", label},
         {"state", s.name},
         {"N", s.p.size()},
         {"steps", steps},
         {"threads", threads},
         {"forceline",
          {{"ns_per_particle_step", row.fl_ns},
           {"kernels", fc::kernel_isa_name(kernel)},
           {"all_ns", fl_all},
           {"listed_pairs_per_particle", best.pairs_per_particle},
           {"contacts_per_particle", best.contacts_per_particle},
           {"rebuilds", best.rebuilds},
           {"ke_per_particle_end", best.ke_end},
           {"phases_ns", timers_json(best.timers, s.p.size(), steps)}}},
         {"settle_ke_per_particle", s.settle_ke},
         {"pinned_cpu", pin.pinned() ? o.cpu : -1}};
  if (also_generic)
    j["forceline_generic"] = {{"ns_per_particle_step", row.generic_ns}, {"all_ns", generic_all}};
  if (lbest.ok) {
    j["lammps"] = {{"ns_per_particle_step", row.lmp_ns},
                   {"all_ns", lmp_all},
                   {"ranks", ranks},
                   {"neighs_per_atom", lbest.neighs_per_atom},
                   {"neighbor_builds", lbest.builds}};
    j["ratio"] = row.fl_ns / row.lmp_ns;
    if (also_generic) j["ratio_generic"] = row.generic_ns / row.lmp_ns;
  } else if (!lbest.error.empty()) {
    j["lammps"] = {{"error", lbest.error}};
  }
  return j;
}

// Throughput of two independent realisations (threads = 1 each, two std::threads) against
// one, on the same state; with `lammps`, the same for two lmp processes against one (their
// loop times: the slower of the two against the lone one), what the host allows a code
// that shares nothing between the two.
json bench_realisations(const Options& o, const State& s, std::int64_t steps, bool lammps) {
  double t1 = std::numeric_limits<double>::infinity(), t2 = t1;
  double l1 = t1, l2 = t1;
  const std::string dir = o.work + "/realisations_" + s.name + "_" + std::to_string(s.p.size());
  fc::SimulationConfig cfg = s.cfg;
  cfg.threads = 1;
  // Each Simulation is built and set up in the thread that runs it, as forceline run's
  // workers do (ensemble/ensemble_runner.cpp): its memory is then allocated (from that
  // thread's malloc arena) and first written by the thread that runs it. Built on the main
  // thread, two beds of 55 296 grains ran at x1.66-1.67 here against x1.97-2.01 so
  // (session 25, docs/PERFORMANCE.md). The clock starts when every thread has set up and
  // stops when the last has run its steps.
  const auto concurrent = [&](int count) {
    std::atomic<int> ready{0};
    std::atomic<bool> go{false};
    std::vector<double> end(static_cast<std::size_t>(count));
    std::vector<std::thread> threads;
    for (int q = 0; q < count; ++q)
      threads.emplace_back([&, q] {
        fc::Simulation sim(cfg, s.p);
        sim.setup();
        ready.fetch_add(1);
        while (!go.load()) std::this_thread::yield();
        sim.run(steps);
        end[static_cast<std::size_t>(q)] = now_s();
      });
    while (ready.load() < count) std::this_thread::yield();
    const double t0 = now_s();
    go = true;
    for (auto& t : threads) t.join();
    return *std::max_element(end.begin(), end.end()) - t0;
  };
  for (int r = 0; r < o.repeat; ++r) {
    {
      const PinnedToCpu pin(o.cpu);  // the lone realisation where the one-thread cases run
      t1 = std::min(t1, concurrent(1));
    }
    t2 = std::min(t2, concurrent(2));
    if (lammps) {
      const LmpResult one = [&] {
        const PinnedToCpu pin(o.cpu);
        return run_lammps(dir + "/one", s, steps, 1);
      }();
      const auto [a, b] = run_lammps_two(dir, s, steps);
      if (!one.ok || !a.ok || !b.ok) {
        std::fprintf(stderr, "LAMMPS failed on two realisations of %s: %s\n", s.name.c_str(),
                     (!one.ok ? one
                      : !a.ok ? a
                              : b)
                         .error.c_str());
        lammps = false;
        lammps_failed = true;
        l1 = l2 = std::numeric_limits<double>::infinity();
        continue;
      }
      l1 = std::min(l1, one.loop_s);
      l2 = std::min(l2, std::max(a.loop_s, b.loop_s));
    }
  }
  const double ratio = 2 * t1 / t2;
  std::printf("2 realisations x 1 thread vs 1 (%s, N %zu, %lld steps): throughput x%.2f",
              s.name.c_str(), s.p.size(), static_cast<long long>(steps), ratio);
  json j{{"state", s.name},
         {"N", s.p.size()},
         {"steps", steps},
         {"one_s", t1},
         {"two_s", t2},
         {"throughput_ratio", ratio},
         {"one_ns", ns_per(t1, s.p.size(), steps)}};
  if (lammps) {
    std::printf("; LAMMPS, two lmp processes vs one: x%.2f", 2 * l1 / l2);
    j["lammps"] = {{"one_loop_s", l1}, {"two_loop_s", l2}, {"throughput_ratio", 2 * l1 / l2}};
  }
  std::printf("\n");
  return j;
}

// The same work on each CPU in turn: `steps` of `bed` at one thread, pinned there. What each
// core gave the code at that moment: on a host whose cores differ (a busy neighbour on one)
// this shows it, and with it what the checks that use both cores (two threads, two
// realisations) are measured against.
json cpu_probe(const State& bed, std::int64_t steps) {
  json j = json::array();
  const int cpus = static_cast<int>(std::thread::hardware_concurrency());
  double lo = std::numeric_limits<double>::infinity(), hi = 0;
  std::printf("one thread of %s (N %zu, %lld steps) on each CPU, ns per particle-step:",
              bed.name.c_str(), bed.p.size(), static_cast<long long>(steps));
  for (int c = 0; c < cpus; ++c) {
    const PinnedToCpu pin(c);
    if (!pin.pinned()) continue;
    const double ns = ns_per(run_forceline(bed, steps, 1).seconds, bed.p.size(), steps);
    std::printf(" CPU %d %.1f", c, ns);
    j.push_back({{"cpu", c}, {"ns_per_particle_step", ns}});
    lo = std::min(lo, ns);
    hi = std::max(hi, ns);
  }
  std::printf("\n");
  if (hi > 1.1 * lo)  // the spread of one CPU's repeats on a quiet host is a few per cent
    std::printf(
        "the CPUs differ by %.0f %%: a one-thread time is then that of one core only, and the "
        "checks that use two cores (two threads, two realisations) are against the pinned one\n",
        100 * (hi / lo - 1));
  std::fflush(stdout);
  return j;
}

// The blow-up guard's cost (issue 9): case 1 with the overlap guard on and off
// (SimulationConfig::guard compiles its tracking out of the pair loop), one thread,
// interleaved on/off/off/on/... so that a change of load hits both alike; best of `repeat`.
json bench_guard(const Options& o, const State& bed, std::int64_t steps) {
  double best[2] = {std::numeric_limits<double>::infinity(),
                    std::numeric_limits<double>::infinity()};
  std::vector<double> all[2];
  const PinnedToCpu pin(o.cpu);
  for (int r = 0; r < o.repeat; ++r)
    for (int k = 0; k < 2; ++k) {
      const int on = (r + k) % 2 == 0 ? 1 : 0;  // on, off, off, on, on, off, ...
      State s = bed;
      s.cfg.guard = on == 1;
      const FlResult f = run_forceline(s, steps, 1);
      const double ns = ns_per(f.seconds, s.p.size(), steps);
      all[on].push_back(ns);
      best[on] = std::min(best[on], ns);
    }
  const double cost = best[1] / best[0] - 1;
  std::printf(
      "blow-up guard, case 1 (N %zu, %lld steps, best of %d): on %.1f ns, off %.1f ns per "
      "particle-step: cost %+.2f%%\n",
      bed.p.size(), static_cast<long long>(steps), o.repeat, best[1], best[0], 100 * cost);
  return {{"state", bed.name},   {"N", bed.p.size()},    {"steps", steps},
          {"repeat", o.repeat},  {"on_ns", best[1]},     {"off_ns", best[0]},
          {"on_all_ns", all[1]}, {"off_all_ns", all[0]}, {"cost_fraction", cost}};
}

std::vector<int> parse_cases(const std::string& s) {
  std::vector<int> v;
  std::stringstream ss(s);
  std::string t;
  while (std::getline(ss, t, ',')) v.push_back(std::stoi(t));
  return v;
}

bool wants(const Options& o, int c) {
  return std::find(o.cases.begin(), o.cases.end(), c) != o.cases.end();
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    auto value = [&]() -> std::string {
      if (a + 1 >= argc) throw std::invalid_argument(arg + " needs a value");
      return argv[++a];
    };
    if (arg == "--quick")
      o.quick = true;
    else if (arg == "--no-lammps")
      o.lammps = false;
    else if (arg == "--no-scaling")
      o.scaling = false;
    else if (arg == "--guard")
      o.guard = true;
    else if (arg == "--out")
      o.out = value();
    else if (arg == "--cache")
      o.cache = value();
    else if (arg == "--work")
      o.work = value();
    else if (arg == "--steps")
      o.steps = std::stoll(value());
    else if (arg == "--repeat")
      o.repeat = std::stoi(value());
    else if (arg == "--cases")
      o.cases = parse_cases(value());
    else if (arg == "--cpu")
      o.cpu = std::stoi(value());
    else {
      std::fprintf(stderr,
                   "usage: dem_bench [--quick] [--out FILE] [--steps N] [--repeat R] "
                   "[--cases 1,2,3,4] [--cache DIR] [--work DIR] [--no-lammps] "
                   "[--no-scaling] [--guard] [--cpu N]\n");
      return arg == "--help" ? 0 : 2;
    }
  }
  if (o.cpu >= static_cast<int>(std::thread::hardware_concurrency())) {
    std::fprintf(stderr, "dem_bench: --cpu %d: this machine has CPUs 0 to %u\n", o.cpu,
                 std::thread::hardware_concurrency() - 1);
    return 2;
  }
  if (o.quick) {
    o.repeat = 1;
    if (o.steps == 0) o.steps = 20;
  }
  if (o.work.empty()) {
    std::string t = (std::filesystem::temp_directory_path() / "forceline-bench-XXXXXX");
    if (!::mkdtemp(t.data())) throw std::runtime_error("mkdtemp failed");
    o.work = t;
  }
  const bool lammps = o.lammps && have_program("lmp");
  const bool mpi = lammps && have_program("mpirun");
  if (o.lammps && !lammps) std::fprintf(stderr, "lmp not found: forceline timings only\n");

  const std::string load = shell_out("uptime");
  std::fprintf(stderr, "load: %s\n", load.c_str());
  std::vector<Row> rows;
  json out;
  char date[64];
  const std::time_t tt = std::time(nullptr);
  std::strftime(date, sizeof date, "%Y-%m-%d %H:%M %Z", std::localtime(&tt));
  out["date"] = date;
  out["host_cores"] = std::thread::hardware_concurrency();
  out["load_before"] = load;
  out["git"] = shell_out("git -C '" FORCELINE_SOURCE_DIR "' rev-parse --short HEAD 2>/dev/null");
  out["quick"] = o.quick;
  out["kernels"] = fc::kernel_isa_name(fc::resolve_kernel_isa(fc::KernelIsa::automatic));
  out["settings"] = {{"contact", "hooke/history kn 2e5 kt 2/7 kn gamma_n 50 gamma_t 0 mu 0.5"},
                     {"wall", "wall/gran hooke/history, same parameters, mu 0.5"},
                     {"dt", 1e-4},
                     {"skin", 0.1},
                     {"neighbor", "rebuild when any particle moved > skin/2, checked every step"},
                     {"gravity", "1 along -z"}};
  json cases = json::array();

  if (o.guard) {
    out["guard"] = bench_guard(o, settled_bed(o), o.steps ? o.steps : 5000);
    out["load_after"] = shell_out("uptime");
    std::printf("load before: %s\nload after:  %s\n", load.c_str(),
                out["load_after"].get<std::string>().c_str());
    if (!o.out.empty()) {
      std::ofstream(o.out) << out.dump(2) << '\n';
      std::printf("wrote %s\n", o.out.c_str());
    }
    std::error_code ec;
    std::filesystem::remove(o.work, ec);  // unused: removed if it is still empty
    return 0;
  }

  State bed;
  const bool need_bed = wants(o, 1) || wants(o, 2);
  if (need_bed) bed = settled_bed(o);
  const std::int64_t probe_steps = o.steps ? o.steps : 500;
  if (need_bed) out["cpu_probe"]["before"] = cpu_probe(bed, probe_steps);
  if (wants(o, 1)) {
    const std::int64_t steps = o.steps ? o.steps : 5000;
    cases.push_back(bench_case(o, bed, "1 bed 20x20", steps, 1, 1, lammps, rows));
  }
  State big;
  if (wants(o, 2)) {
    big = tiled_bed(bed, 3);
    const std::int64_t steps = o.steps ? o.steps : 1000;
    cases.push_back(bench_case(o, big, "2 bed 60x60", steps, 1, 1, lammps, rows));
  }
  if (wants(o, 3)) {
    State rain = rained_bed(o);
    const std::int64_t steps = o.steps ? o.steps : 2000;
    cases.push_back(bench_case(o, rain, "3 rain 20x20 phi 0.01", steps, 1, 1, lammps, rows));
  }
  if (wants(o, 4)) {
    State silo = settled_silo(o);
    const std::int64_t steps = o.steps ? o.steps : 5000;
    cases.push_back(bench_case(o, silo, "4 silo 2-D W40", steps, 1, 1, lammps, rows));
  }
  out["cases"] = cases;

  if (o.scaling && wants(o, 2)) {
    const std::int64_t steps = o.steps ? o.steps : 1000;
    json sc;
    std::vector<Row> srows;
    const double trip0 = core_round_trip_ns();
    sc["threads2"] = bench_case(o, big, "2 bed 60x60 2 threads", steps, 2, mpi ? 2 : 1, mpi, srows);
    const double trip1 = core_round_trip_ns();
    rows.insert(rows.end(), srows.begin(), srows.end());
    const double fl1 = cases[wants(o, 1) ? 1 : 0]["forceline"]["ns_per_particle_step"];
    const double fl2 = sc["threads2"]["forceline"]["ns_per_particle_step"];
    sc["forceline_speedup_2_threads"] = fl1 / fl2;
    if (sc["threads2"].contains("lammps") &&
        sc["threads2"]["lammps"].contains("ns_per_particle_step") &&
        cases[wants(o, 1) ? 1 : 0].contains("lammps")) {
      const double l1 = cases[wants(o, 1) ? 1 : 0]["lammps"]["ns_per_particle_step"];
      const double l2 = sc["threads2"]["lammps"]["ns_per_particle_step"];
      sc["lammps_speedup_2_ranks"] = l1 / l2;
    }
    // two realisations against one on case 1's bed tiled 1, 2 and 3 times per axis (6144,
    // 24 576 and case 2's 55 296 grains): where their working sets stop fitting the shared
    // last-level cache together. "realisations" is case 2's, the check.
    const State bed2 = tiled_bed(bed, 2);
    const std::pair<const State*, std::int64_t> sizes[] = {
        {&bed, o.steps ? o.steps : 4000}, {&bed2, o.steps ? o.steps : 1000}, {&big, steps}};
    json sweep = json::array();
    for (const auto& [state, n_steps] : sizes)
      sweep.push_back(bench_realisations(o, *state, n_steps, lammps));
    sc["realisations"] = sweep.back();
    sc["realisations_by_size"] = sweep;
    sc["core_round_trip_ns"] = {trip0, trip1, core_round_trip_ns()};
    std::printf(
        "CPU 0 <-> CPU 1 cache-line round trip: %.0f ns before the two-thread run, %.0f "
        "after it, %.0f after the realisations\n",
        trip0, trip1, sc["core_round_trip_ns"][2].get<double>());
    out["scaling"] = sc;
  }

  if (need_bed) out["cpu_probe"]["after"] = cpu_probe(bed, probe_steps);
  if (o.cpu >= 0)
    std::printf("one-thread, one-rank runs of both codes pinned to CPU %d (--cpu)\n", o.cpu);
  out["pinned_cpu"] = o.cpu;
  print_table(rows);
  if (out.contains("scaling")) {
    const auto& sc = out["scaling"];
    std::printf("case 2: forceline 2 threads / 1 thread speedup x%.2f",
                sc["forceline_speedup_2_threads"].get<double>());
    if (sc.contains("lammps_speedup_2_ranks"))
      std::printf(", LAMMPS 2 ranks / 1 rank x%.2f", sc["lammps_speedup_2_ranks"].get<double>());
    std::printf("\n");
  }
  out["load_after"] = shell_out("uptime");
  std::printf("load before: %s\nload after:  %s\n", load.c_str(),
              out["load_after"].get<std::string>().c_str());
  if (!o.out.empty()) {
    const auto parent = std::filesystem::path(o.out).parent_path();
    if (!parent.empty()) std::filesystem::create_directories(parent);
    std::ofstream f(o.out);
    f << out.dump(2) << '\n';
    std::printf("wrote %s\n", o.out.c_str());
  }
  std::error_code ec;
  if (o.quick && !lammps_failed) std::filesystem::remove_all(o.work, ec);
  return 0;
}
