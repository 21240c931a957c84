// Micro-benchmarks of the DEM kernels (issue 7): cell grid + neighbour list build, the
// contact kernel alone (contact_force on touching pairs gathered from a packing), and the
// per-phase cost of a full step (pair loop, walls, integrate) from the phase timers.
// Timings only; nothing is asserted. Best of --repeat.
//
// Usage: kernels_bench [--quick] [--state DUMP] [--repeat R]
//   DUMP defaults to bench-cache/bed_L16x24_s1.dump (dem_bench's settled bed) when present,
//   else a compressed polydisperse lattice with every neighbour in contact.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

#include "core/cell_grid.hpp"
#include "core/contact_model.hpp"
#include "core/lattice.hpp"
#include "core/neighbor_list.hpp"
#include "core/simulation.hpp"
#include "interop/lammps_dump.hpp"

namespace fc = forceline::core;

namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

template <class F>
double best_of(int repeat, F&& f) {
  double b = std::numeric_limits<double>::infinity();
  for (int r = 0; r < repeat; ++r) {
    const double t0 = now_s();
    f();
    b = std::min(b, now_s() - t0);
  }
  return b;
}

fc::SimulationConfig bed_config(double L, double H) {
  fc::SimulationConfig c;  // Silbert 2001 Hooke defaults, dt 1e-4, skin 0.1
  c.box.lo = {0, 0, 0};
  c.box.hi = {L, L, H};
  c.box.periodic = {true, true, false};
  fc::Wall floor;
  floor.name = "floor";
  floor.axis = 2;
  c.walls = {floor};
  c.max_overlap = 1.0;
  return c;
}

volatile double sink;  // keeps the kernel loop from being optimised away

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  int repeat = 5;
  std::string state = "bench-cache/bed_L16x24_s1.dump";
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--quick")
      quick = true;
    else if (arg == "--state" && a + 1 < argc)
      state = argv[++a];
    else if (arg == "--repeat" && a + 1 < argc)
      repeat = std::stoi(argv[++a]);
    else {
      std::fprintf(stderr, "usage: kernels_bench [--quick] [--state DUMP] [--repeat R]\n");
      return 2;
    }
  }
  if (quick) repeat = 1;

  fc::Particles p;
  fc::SimulationConfig cfg;
  if (!quick && std::filesystem::exists(state)) {
    const auto frames = forceline::interop::read_dump(state);
    p = forceline::interop::particles_from_frame(frames.back(), state);
    double zmax = 0;
    for (std::size_t i = 0; i < p.size(); ++i) zmax = std::max(zmax, p.z[i] + p.radius[i]);
    cfg = bed_config(frames.back().box.length(0), zmax + 2);
    std::printf("state: %s (%zu spheres)\n", state.c_str(), p.size());
  } else {
    fc::LatticeSpec s;
    s.n = quick ? std::array<int, 3>{6, 6, 4} : std::array<int, 3>{20, 20, 16};
    s.spacing = 1.0;
    s.d_min = 0.9;
    s.d_max = 1.1;
    s.jitter = 0.02;
    p = fc::make_lattice(s);
    cfg = bed_config(s.n[0] * s.spacing, s.n[2] * s.spacing + 2);
    std::printf("state: compressed lattice (%zu spheres)\n", p.size());
  }
  const std::size_t n = p.size();
  const std::int64_t steps = quick ? 5 : 1000;

  // 1. neighbour build: counting-sort grid + half list with history carry, on sorted data
  {
    fc::Simulation sim(cfg, p);
    sim.setup();  // particles now in cell order
    const fc::Particles& q = sim.particles();
    double rmax = 0;
    for (double r : q.radius) rmax = std::max(rmax, r);
    fc::CellGrid grid;
    fc::NeighborList nl;
    std::vector<std::int32_t> prev(n);
    std::iota(prev.begin(), prev.end(), 0);
    fc::NeighborInput in{&cfg.box, q.x, q.y, q.z, q.radius, q.flags, cfg.skin};
    const double tg =
        best_of(repeat, [&] { grid.build(cfg.box, 2 * rmax + cfg.skin, q.x, q.y, q.z); });
    nl.build(grid, in, prev, 1);
    const double tn = best_of(repeat, [&] { nl.build(grid, in, prev, 1); });
    std::printf("cell grid build        %8.1f ns/particle\n", tg * 1e9 / n);
    std::printf("neighbour list build   %8.1f ns/particle (%.2f pairs/particle, history carried)\n",
                tn * 1e9 / n, static_cast<double>(nl.rows().pairs()) / n);
  }

  // 2. the contact kernel alone, on the touching pairs of the packing
  {
    fc::Simulation sim(cfg, p);
    sim.setup();
    sim.evaluate_contacts();
    const fc::Particles& q = sim.particles();
    std::vector<fc::ContactInput> in;
    for (const auto& c : sim.contacts()) {
      if (c.j < 0) continue;
      const auto i = static_cast<std::size_t>(c.i), j = static_cast<std::size_t>(c.j);
      fc::ContactInput k{};
      const double r = q.radius[i] + q.radius[j] - c.overlap;
      k.delx = c.nx * r, k.dely = c.ny * r, k.delz = c.nz * r;
      k.rsq = k.delx * k.delx + k.dely * k.dely + k.delz * k.delz;
      k.radsum = q.radius[i] + q.radius[j];
      k.hertz_a = q.radius[i], k.hertz_b = q.radius[j], k.hertz_den = k.radsum;
      k.vr1 = q.vx[i] - q.vx[j], k.vr2 = q.vy[i] - q.vy[j], k.vr3 = q.vz[i] - q.vz[j];
      k.ws1 = q.radius[i] * q.wx[i] + q.radius[j] * q.wx[j];
      k.ws2 = q.radius[i] * q.wy[i] + q.radius[j] * q.wy[j];
      k.ws3 = q.radius[i] * q.wz[i] + q.radius[j] * q.wz[j];
      k.meff = q.mass[i] * q.mass[j] / (q.mass[i] + q.mass[j]);
      k.mu = cfg.contact.mu;
      in.push_back(k);
    }
    // a small sticking shear on every contact; no history update, so each sweep is the
    // same work (updating it would drive every contact onto the Coulomb cone)
    std::vector<double> shear(3 * in.size(), 1e-6);
    const int sweeps = quick ? 2 : 200;
    const double t = best_of(repeat, [&] {
      double acc = 0;
      for (int s = 0; s < sweeps; ++s)
        for (std::size_t c = 0; c < in.size(); ++c) {
          const auto o = fc::contact_force<fc::ContactLaw::hooke>(cfg.contact, in[c], &shear[3 * c],
                                                                  false, cfg.dt);
          acc += o.fx + o.tor2;
        }
      sink = acc;
    });
    std::printf("contact kernel (hooke) %8.2f ns/contact (%zu contacts, %.2f per particle)\n",
                t * 1e9 / (static_cast<double>(in.size()) * sweeps), in.size(),
                static_cast<double>(in.size()) / n);
  }

  // 3. phases of a full step, at 1 and 2 threads, with each pair loop this CPU runs
  std::vector<fc::KernelIsa> kernels{fc::KernelIsa::generic};
  if (fc::avx512_kernels_available()) kernels.insert(kernels.begin(), fc::KernelIsa::avx512);
  for (const fc::KernelIsa kernel : kernels)
    for (int threads : {1, 2}) {
      fc::SimulationConfig c = cfg;
      c.threads = threads;
      c.kernel = kernel;
      fc::PhaseTimers best;
      double best_total = std::numeric_limits<double>::infinity();
      for (int r = 0; r < repeat; ++r) {
        fc::Simulation sim(c, p);
        sim.setup();
        sim.timers().reset();
        sim.run(steps);
        if (sim.timers().total() < best_total)
          best_total = sim.timers().total(), best = sim.timers();
      }
      std::printf("step phases, %d thread(s), %s pair loop, ns/particle-step:", threads,
                  fc::kernel_isa_name(kernel));
      for (int ph = 0; ph < static_cast<int>(fc::Phase::count); ++ph) {
        const auto e = static_cast<fc::Phase>(ph);
        std::printf("  %s %.1f", fc::PhaseTimers::name(e),
                    best.seconds(e) * 1e9 / (static_cast<double>(n) * steps));
      }
      std::printf("  total %.1f\n", best_total * 1e9 / (static_cast<double>(n) * steps));
    }
  return 0;
}
