#include "core/simulation.hpp"

#include "core/integrate.hpp"
#include "core/parallel_chunks.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <sstream>

// Construction, checkpoints, insertion and removal, the neighbour rebuild and the
// integrator; the force evaluation is in simulation_forces.cpp.
namespace forceline::core {

namespace {
// The integrator's loops of the build the simulation runs.
IntegratorLoops integrator_loops_for(KernelIsa k) {
#if defined(FORCELINE_AVX512_KERNEL)
  if (k == KernelIsa::avx512) return avx512::integrator_loops();
#endif
  (void)k;
  return kernel_generic::integrator_loops();
}
}  // namespace

Simulation::Simulation(SimulationConfig config, Particles particles)
    : cfg_(std::move(config)),
      kernel_(resolve_kernel_isa(cfg_.kernel)),
      loops_(integrator_loops_for(kernel_)),
      p_(std::move(particles)) {
  if (!(cfg_.dt > 0)) throw std::invalid_argument("time step must be positive");
  if (!(cfg_.skin >= 0)) throw std::invalid_argument("neighbour skin must be non-negative");
  cfg_.threads = std::max(1, cfg_.threads);
  st_.wall_hist.resize(cfg_.walls.size());
  diag_.wall_force.assign(cfg_.walls.size(), {0, 0, 0});
  st_.prev_index.assign(p_.size(), -1);
  for (auto& h : st_.wall_hist) {
    h.s0.assign(p_.size(), 0);
    h.s1.assign(p_.size(), 0);
    h.s2.assign(p_.size(), 0);
  }
}

SimulationState Simulation::export_state() const {
  SimulationState s;
  s.rows = st_.nlist.rows();
  s.reference = st_.reference;
  s.prev_index = st_.prev_index;
  for (const auto& h : st_.wall_hist) {
    std::vector<double> v(3 * h.s0.size());
    for (std::size_t i = 0; i < h.s0.size(); ++i) {
      v[3 * i] = h.s0[i];
      v[3 * i + 1] = h.s1[i];
      v[3 * i + 2] = h.s2[i];
    }
    s.wall_shear.push_back(std::move(v));
  }
  s.walls = cfg_.walls;
  s.step = st_.step;
  s.time = st_.time;
  s.force_rebuild = st_.force_rebuild;
  s.setup_done = st_.setup_done;
  return s;
}

Simulation::Simulation(SimulationConfig config, Particles particles, const SimulationState& s)
    : Simulation(std::move(config), std::move(particles)) {
  const std::size_t n = p_.size();
  if (s.prev_index.size() != n || s.wall_shear.size() != cfg_.walls.size() ||
      s.walls.size() != cfg_.walls.size())
    throw std::invalid_argument("checkpoint state does not match the particles or the walls");
  // A list over other particles is a checkpoint taken after grains were added or removed
  // and before the rebuild that this flags (remove_particles, particles_added); prev_index
  // then maps each particle to its row in that list.
  const bool stale = s.rows.rows() != n || s.reference[0].size() != n;
  if (s.setup_done && stale && !s.force_rebuild)
    throw std::invalid_argument("checkpoint neighbour list does not match the particles");
  for (const std::int32_t k : s.prev_index)
    if (k < -1 || (k >= 0 && static_cast<std::size_t>(k) >= s.rows.rows()))
      throw std::invalid_argument("checkpoint previous index past the neighbour list");
  if (const auto defect = s.rows.check())
    throw std::invalid_argument("checkpoint neighbour list (" + std::string(defect.dataset) +
                                "): " + defect.message);
  st_.nlist.restore(s.rows, cfg_.threads,
                    NeighborInput{&cfg_.box, p_.x, p_.y, p_.z, p_.radius, p_.flags, cfg_.skin},
                    stale);
  st_.reference = s.reference;
  st_.prev_index = s.prev_index;
  for (std::size_t w = 0; w < st_.wall_hist.size(); ++w) {
    if (s.wall_shear[w].size() != 3 * n)
      throw std::invalid_argument("checkpoint wall history does not match the particles");
    for (std::size_t i = 0; i < n; ++i) {
      st_.wall_hist[w].s0[i] = s.wall_shear[w][3 * i];
      st_.wall_hist[w].s1[i] = s.wall_shear[w][3 * i + 1];
      st_.wall_hist[w].s2[i] = s.wall_shear[w][3 * i + 2];
    }
  }
  cfg_.walls = s.walls;
  st_.step = s.step;
  st_.time = s.time;
  st_.force_rebuild = s.force_rebuild;
  st_.setup_done = s.setup_done;
}

void Simulation::particles_added() {
  const std::size_t n = p_.size();
  st_.prev_index.resize(n, -1);
  for (auto& h : st_.wall_hist) {
    h.s0.resize(n, 0);
    h.s1.resize(n, 0);
    h.s2.resize(n, 0);
  }
  st_.force_rebuild = true;
}

void Simulation::remove_particles(const std::vector<unsigned char>& keep) {
  std::vector<std::int32_t> order;
  order.reserve(p_.size());
  for (std::size_t i = 0; i < p_.size(); ++i)
    if (keep[i]) order.push_back(static_cast<std::int32_t>(i));
  if (order.size() == p_.size()) return;
  p_.permute(order, ws_.scratch);
  std::vector<std::int32_t> prev(order.size());
  for (std::size_t k = 0; k < order.size(); ++k)
    prev[k] = st_.prev_index[static_cast<std::size_t>(order[k])];
  st_.prev_index.swap(prev);
  for (auto& h : st_.wall_hist) {
    permute_array(h.s0, order, ws_.scratch);
    permute_array(h.s1, order, ws_.scratch);
    permute_array(h.s2, order, ws_.scratch);
  }
  st_.force_rebuild = true;
}

void Simulation::rebuild() {
  const std::size_t n = p_.size();
  const Box& box = cfg_.box;
  double rmax = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    p_.x[i] = box.wrap(0, p_.x[i]);
    p_.y[i] = box.wrap(1, p_.y[i]);
    p_.z[i] = box.wrap(2, p_.z[i]);
    if (!std::isfinite(p_.x[i]) || !std::isfinite(p_.y[i]) || !std::isfinite(p_.z[i])) {
      std::ostringstream m;
      m << "step " << st_.step << ": particle id " << p_.id[i] << " has a non-finite position ("
        << p_.x[i] << ", " << p_.y[i] << ", " << p_.z[i] << "): the run blew up";
      throw SimulationError(m.str());
    }
    rmax = std::max(rmax, p_.radius[i]);
  }
  ws_.cell_cut = 2 * rmax + cfg_.skin;
  for (int a = 0; a < 3; ++a)
    if (box.periodic[a] && box.length(a) <= 2 * ws_.cell_cut) {
      std::ostringstream m;
      m << "periodic axis "
        << "xyz"[a] << " of length " << box.length(a)
        << " is not longer than twice the neighbour cutoff " << ws_.cell_cut;
      throw std::invalid_argument(m.str());
    }
  ws_.grid.build(box, std::max(ws_.cell_cut, 1e-12), p_.x, p_.y, p_.z, cfg_.threads);
  const auto order = ws_.grid.order();
  p_.permute(order, ws_.scratch);
  for (auto& h : st_.wall_hist) {
    permute_array(h.s0, order, ws_.scratch);
    permute_array(h.s1, order, ws_.scratch);
    permute_array(h.s2, order, ws_.scratch);
  }
  ws_.order_scratch.resize(n);
  for (std::size_t k = 0; k < n; ++k)
    ws_.order_scratch[k] = st_.prev_index[static_cast<std::size_t>(order[k])];
  NeighborInput in{&cfg_.box, p_.x, p_.y, p_.z, p_.radius, p_.flags, cfg_.skin};
  st_.nlist.build(ws_.grid, in, ws_.order_scratch, cfg_.threads);
  st_.prev_index.resize(n);
  std::iota(st_.prev_index.begin(), st_.prev_index.end(), 0);
  for (int a = 0; a < 3; ++a) st_.reference[a].resize(n);
  std::copy(p_.x.begin(), p_.x.end(), st_.reference[0].begin());
  std::copy(p_.y.begin(), p_.y.end(), st_.reference[1].begin());
  std::copy(p_.z.begin(), p_.z.end(), st_.reference[2].begin());
  st_.force_rebuild = false;
  ws_.wall_near_valid = false;
  ++diag_.rebuilds;
}

bool Simulation::needs_rebuild() const {
  // the test itself ran in the drift (initial_integrate: drift_check), one flag per thread
  return st_.force_rebuild ||
         std::any_of(ws_.moved.begin(), ws_.moved.end(), [](char c) { return c != 0; });
}

namespace {
void kick(const IntegratorLoops& f, Particles& p, std::size_t b, std::size_t e, double dtf) {
  f.kick_linear(p.vx.data(), p.vy.data(), p.vz.data(), p.fx.data(), p.fy.data(), p.fz.data(),
                p.mass.data(), p.flags.data(), b, e, dtf);
  f.kick_angular(p.wx.data(), p.wy.data(), p.wz.data(), p.tx.data(), p.ty.data(), p.tz.data(),
                 p.mass.data(), p.radius.data(), p.flags.data(), b, e, dtf / kSphereInertia);
}
}  // namespace

void Simulation::initial_integrate() {
  const double dtf = 0.5 * cfg_.dt;
  const double dtv = cfg_.dt;
  const IntegratorLoops& f = loops_;
  // the rebuild test (moved more than half the skin since the last build) on the positions
  // as they are written; not needed when a rebuild is due anyway (then the references may
  // also be those of fewer particles)
  const std::size_t n = p_.size();
  const bool check = !st_.force_rebuild && st_.reference[0].size() == n;
  const double thr = 0.25 * cfg_.skin * cfg_.skin;
  ws_.moved.assign(static_cast<std::size_t>(cfg_.threads), 0);  // allocates only the first time
  parallel_chunks(cfg_.threads, n, [&](int t, std::size_t b, std::size_t e) {
    kick(f, p_, b, e, dtf);
    if (check)
      ws_.moved[static_cast<std::size_t>(t)] =
          f.drift_check(p_.x.data(), p_.y.data(), p_.z.data(), p_.vx.data(), p_.vy.data(),
                        p_.vz.data(), st_.reference[0].data(), st_.reference[1].data(),
                        st_.reference[2].data(), b, e, dtv, thr);
    else
      f.drift(p_.x.data(), p_.y.data(), p_.z.data(), p_.vx.data(), p_.vy.data(), p_.vz.data(), b, e,
              dtv);
  });
  for (auto& w : cfg_.walls) w.advance(cfg_.dt);
}

void Simulation::final_integrate() {
  const double dtf = 0.5 * cfg_.dt;
  parallel_chunks(cfg_.threads, p_.size(),
                  [&](int, std::size_t b, std::size_t e) { kick(loops_, p_, b, e, dtf); });
}

void Simulation::setup() {
  {
    ScopedPhase sp(diag_.timers, Phase::neighbor);
    rebuild();
  }
  compute_forces(false);
  st_.setup_done = true;
}

void Simulation::step() {
  if (!st_.setup_done) setup();
  {
    ScopedPhase sp(diag_.timers, Phase::integrate);
    initial_integrate();
  }
  {
    ScopedPhase sp(diag_.timers, Phase::neighbor);
    if (needs_rebuild()) rebuild();
  }
  compute_forces(true);
  {
    ScopedPhase sp(diag_.timers, Phase::integrate);
    final_integrate();
  }
  ++st_.step;
  st_.time += cfg_.dt;
}

void Simulation::run(std::int64_t steps) {
  for (std::int64_t s = 0; s < steps; ++s) step();
}

void Simulation::evaluate_contacts() {
  if (st_.force_rebuild || !st_.setup_done) {
    ScopedPhase sp(diag_.timers, Phase::neighbor);
    rebuild();
  }
  // the history is evaluated on a copy (the Coulomb rescale would change it); the particle
  // forces are those of this evaluation, so that contacts and residual accelerations agree
  NeighborRows saved = st_.nlist.rows();
  std::vector<WallHistory> saved_walls = st_.wall_hist;
  ws_.record = true;
  compute_forces(false);
  st_.nlist.rows() = std::move(saved);
  st_.wall_hist = std::move(saved_walls);
}

}  // namespace forceline::core
