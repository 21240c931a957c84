#include "core/simulation.hpp"

#include "core/integrate.hpp"
#include "core/pair_rows.hpp"

#include <omp.h>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numeric>
#include <sstream>

namespace forceline::core {

namespace {
constexpr double kInertia = 0.4;  // solid sphere, I = 2/5 m r^2 (fix nve/sphere)

// The integrator's loops of the build the simulation runs.
IntegratorLoops integrator_loops_for(KernelIsa k) {
#if defined(FORCELINE_AVX512_KERNEL)
  if (k == KernelIsa::avx512) return avx512::integrator_loops();
#endif
  (void)k;
  return kernel_generic::integrator_loops();
}

template <class F>
void parallel_chunks(int threads, std::size_t n, F&& f) {
  if (threads <= 1) {
    f(0, std::size_t{0}, n);
    return;
  }
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num();
    const int nt = omp_get_num_threads();
    f(t, n * static_cast<std::size_t>(t) / static_cast<std::size_t>(nt),
      n * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(nt));
  }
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
  wall_hist_.resize(cfg_.walls.size());
  wall_force_.assign(cfg_.walls.size(), {0, 0, 0});
  prev_index_.assign(p_.size(), -1);
  for (auto& h : wall_hist_) {
    h.s0.assign(p_.size(), 0);
    h.s1.assign(p_.size(), 0);
    h.s2.assign(p_.size(), 0);
  }
}

DynamicState Simulation::export_state() const {
  DynamicState s;
  s.rows = nlist_.rows();
  s.reference = ref_;
  s.prev_index = prev_index_;
  for (const auto& h : wall_hist_) {
    std::vector<double> v(3 * h.s0.size());
    for (std::size_t i = 0; i < h.s0.size(); ++i) {
      v[3 * i] = h.s0[i];
      v[3 * i + 1] = h.s1[i];
      v[3 * i + 2] = h.s2[i];
    }
    s.wall_shear.push_back(std::move(v));
  }
  s.walls = cfg_.walls;
  s.step = step_;
  s.time = time_;
  s.force_rebuild = force_rebuild_;
  s.setup_done = setup_done_;
  return s;
}

Simulation::Simulation(SimulationConfig config, Particles particles, const DynamicState& s)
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
  nlist_.restore(s.rows, cfg_.threads,
                 NeighborInput{&cfg_.box, p_.x, p_.y, p_.z, p_.radius, p_.flags, cfg_.skin},
                 stale);
  ref_ = s.reference;
  prev_index_ = s.prev_index;
  for (std::size_t w = 0; w < wall_hist_.size(); ++w) {
    if (s.wall_shear[w].size() != 3 * n)
      throw std::invalid_argument("checkpoint wall history does not match the particles");
    for (std::size_t i = 0; i < n; ++i) {
      wall_hist_[w].s0[i] = s.wall_shear[w][3 * i];
      wall_hist_[w].s1[i] = s.wall_shear[w][3 * i + 1];
      wall_hist_[w].s2[i] = s.wall_shear[w][3 * i + 2];
    }
  }
  cfg_.walls = s.walls;
  step_ = s.step;
  time_ = s.time;
  force_rebuild_ = s.force_rebuild;
  setup_done_ = s.setup_done;
}

void Simulation::particles_added() {
  const std::size_t n = p_.size();
  prev_index_.resize(n, -1);
  for (auto& h : wall_hist_) {
    h.s0.resize(n, 0);
    h.s1.resize(n, 0);
    h.s2.resize(n, 0);
  }
  force_rebuild_ = true;
}

void Simulation::remove_particles(const std::vector<unsigned char>& keep) {
  std::vector<std::int32_t> order;
  order.reserve(p_.size());
  for (std::size_t i = 0; i < p_.size(); ++i)
    if (keep[i]) order.push_back(static_cast<std::int32_t>(i));
  if (order.size() == p_.size()) return;
  p_.permute(order, scratch_);
  std::vector<std::int32_t> prev(order.size());
  for (std::size_t k = 0; k < order.size(); ++k)
    prev[k] = prev_index_[static_cast<std::size_t>(order[k])];
  prev_index_.swap(prev);
  for (auto& h : wall_hist_) {
    permute_array(h.s0, order, scratch_);
    permute_array(h.s1, order, scratch_);
    permute_array(h.s2, order, scratch_);
  }
  force_rebuild_ = true;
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
      m << "step " << step_ << ": particle id " << p_.id[i] << " has a non-finite position ("
        << p_.x[i] << ", " << p_.y[i] << ", " << p_.z[i] << "): the run blew up";
      throw SimulationError(m.str());
    }
    rmax = std::max(rmax, p_.radius[i]);
  }
  cell_cut_ = 2 * rmax + cfg_.skin;
  for (int a = 0; a < 3; ++a)
    if (box.periodic[a] && box.length(a) <= 2 * cell_cut_) {
      std::ostringstream m;
      m << "periodic axis "
        << "xyz"[a] << " of length " << box.length(a)
        << " is not longer than twice the neighbour cutoff " << cell_cut_;
      throw std::invalid_argument(m.str());
    }
  grid_.build(box, std::max(cell_cut_, 1e-12), p_.x, p_.y, p_.z, cfg_.threads);
  const auto order = grid_.order();
  p_.permute(order, scratch_);
  for (auto& h : wall_hist_) {
    permute_array(h.s0, order, scratch_);
    permute_array(h.s1, order, scratch_);
    permute_array(h.s2, order, scratch_);
  }
  order_scratch_.resize(n);
  for (std::size_t k = 0; k < n; ++k)
    order_scratch_[k] = prev_index_[static_cast<std::size_t>(order[k])];
  NeighborInput in{&cfg_.box, p_.x, p_.y, p_.z, p_.radius, p_.flags, cfg_.skin};
  nlist_.build(grid_, in, order_scratch_, cfg_.threads);
  prev_index_.resize(n);
  std::iota(prev_index_.begin(), prev_index_.end(), 0);
  for (int a = 0; a < 3; ++a) ref_[a].resize(n);
  std::copy(p_.x.begin(), p_.x.end(), ref_[0].begin());
  std::copy(p_.y.begin(), p_.y.end(), ref_[1].begin());
  std::copy(p_.z.begin(), p_.z.end(), ref_[2].begin());
  force_rebuild_ = false;
  wall_near_valid_ = false;
  ++rebuilds_;
}

bool Simulation::needs_rebuild() const {
  // the test itself ran in the drift (initial_integrate: drift_check), one flag per thread
  return force_rebuild_ ||
         std::any_of(moved_.begin(), moved_.end(), [](char c) { return c != 0; });
}

void Simulation::pack_particles(std::size_t begin, std::size_t end) {
  const auto pack = [this](std::size_t i) {
    packed_pos_[i] = {p_.x[i], p_.y[i], p_.z[i], p_.radius[i]};
    packed_motion_[i] = {p_.vx[i], p_.vy[i], p_.vz[i],   p_.wx[i],
                         p_.wy[i], p_.wz[i], p_.mass[i], (p_.flags[i] & kFrozen) ? 1.0 : 0.0};
  };
  const NeighborRows& nb = nlist_.rows();
  // The force loop reads the records of rows that have pairs and of their partners only.
  // On a sparse list (grains raining through the air: 0.01 pairs per particle) those are
  // packed alone, found from the offsets and the pair list (4 bytes per particle and 4 per
  // pair instead of 192 per particle); a partner is packed by the thread that owns its row
  // range, so no record is written by two threads. Which records are packed does not
  // change any value the loop reads.
  if (4 * nb.pairs() >= p_.size()) {
    for (std::size_t i = begin; i < end; ++i) pack(i);
    return;
  }
  const std::int32_t* off = nb.offsets.data();
  for (std::size_t i = begin; i < end; ++i)
    if (off[i + 1] > off[i]) pack(i);
  for (const std::int32_t j : nb.j)
    if (static_cast<std::size_t>(j) >= begin && static_cast<std::size_t>(j) < end)
      pack(static_cast<std::size_t>(j));
}

template <ContactLaw Law, bool Record>
void Simulation::pair_forces(bool update_history) {
  const std::size_t n = p_.size();
  const int T = cfg_.threads;
  if constexpr (Record) contacts_.assign(nlist_.rows().pairs(), Contact{-1, -1, -1});
  max_overlap_ = 0.0;
  if (pair_blocks_.size() < static_cast<std::size_t>(T))
    pair_blocks_.resize(static_cast<std::size_t>(T));
  // the guard's overlap tracking is compiled out of the loop when it is off; the contacts
  // are recorded by the generic build only (a rare evaluation)
  using Rows = void (*)(const PairRowsView&, std::size_t, std::size_t, PairBlock&, std::size_t,
                        double*, bool, double&);
  Rows rows = cfg_.guard ? &kernel_generic::pair_rows<Law, Record, true>
                         : &kernel_generic::pair_rows<Law, Record, false>;
#if defined(FORCELINE_AVX512_KERNEL)
  if constexpr (!Record)
    if (kernel_ == KernelIsa::avx512)
      rows = cfg_.guard ? &avx512::pair_rows<Law, true> : &avx512::pair_rows<Law, false>;
#endif
  // zeroes [lo, hi) of the forces and torques
  const auto clear = [this](std::size_t lo, std::size_t hi) {
    for (auto* f : {&p_.fx, &p_.fy, &p_.fz, &p_.tx, &p_.ty, &p_.tz})
      std::fill(f->begin() + static_cast<std::ptrdiff_t>(lo),
                f->begin() + static_cast<std::ptrdiff_t>(hi), 0.0);
  };
  packed_pos_.resize(n);  // allocates only when the particles grow
  packed_motion_.resize(n);
  NeighborRows& nb = nlist_.rows();
  const PairRowsView view{p_.fx.data(),
                          p_.fy.data(),
                          p_.fz.data(),
                          p_.tx.data(),
                          p_.ty.data(),
                          p_.tz.data(),
                          cfg_.contact,
                          cfg_.dt,
                          {cfg_.box.length(0), cfg_.box.length(1), cfg_.box.length(2)},
                          packed_pos_.data(),
                          packed_motion_.data(),
                          nb.offsets.data(),
                          nb.j.data(),
                          nb.live.data(),
                          nb.image.data(),
                          nb.s0.data(),
                          nb.s1.data(),
                          nb.s2.data(),
                          contacts_.data()};
  if (T == 1) {
    clear(0, n);
    pack_particles(0, n);
    rows(view, 0, n, pair_blocks_[0].block, n, nullptr, update_history, max_overlap_);
  } else {
    if (static_cast<int>(thread_buf_.size()) < T) thread_buf_.resize(static_cast<std::size_t>(T));
    // per-thread overlap maxima in member buffers: no allocation in the step loop
    thread_max_ov_.assign(static_cast<std::size_t>(T), 0.0);
    double* tmax = thread_max_ov_.data();
    const auto part = nlist_.row_partition();
    const auto reach = nlist_.partition_reach();
#pragma omp parallel num_threads(T)
    {
      const auto t = static_cast<std::size_t>(omp_get_thread_num());
      // thread t writes its own particles [part[t], part[t + 1]) directly and buffers what
      // it adds to later threads' particles, [part[t + 1], reach[t]) less the gap its rows
      // write nothing to: only that is cleared and summed, not 6 n values per thread
      const auto split = static_cast<std::size_t>(part[t + 1]);
      auto& buf = thread_buf_[t];
      const std::size_t len = 6 * (static_cast<std::size_t>(reach[t]) - split);
      if (buf.size() < len) buf.resize(len);  // grows only when the partners reach further
      const auto [gap_lo, gap_hi] = nlist_.partition_gap(t);
      std::fill(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(6 * (gap_lo - split)), 0.0);
      std::fill(buf.begin() + static_cast<std::ptrdiff_t>(6 * (gap_hi - split)),
                buf.begin() + static_cast<std::ptrdiff_t>(len), 0.0);
      clear(static_cast<std::size_t>(part[t]), split);  // only this thread writes these
      pack_particles(static_cast<std::size_t>(part[t]), split);
#pragma omp barrier  // every thread reads partners packed by others
      rows(view, static_cast<std::size_t>(part[t]), split, pair_blocks_[t].block, split, buf.data(),
           update_history, tmax[t]);
#pragma omp barrier
      // each thread adds the earlier threads' contributions to its own particles, in thread
      // order: deterministic for a fixed thread count
      const auto lo = static_cast<std::size_t>(part[t]);
      const auto hi = static_cast<std::size_t>(part[t + 1]);
      double* f[6] = {p_.fx.data(), p_.fy.data(), p_.fz.data(),
                      p_.tx.data(), p_.ty.data(), p_.tz.data()};
      for (std::size_t u = 0; u < t; ++u) {
        const auto from = static_cast<std::size_t>(part[u + 1]);
        const auto [gap_lo, gap_hi] = nlist_.partition_gap(u);
        const double* src = thread_buf_[u].data();
        const auto add = [&](std::size_t b, std::size_t e) {
          for (std::size_t i = std::max(lo, b); i < std::min(hi, e); ++i)
            for (std::size_t c = 0; c < 6; ++c) f[c][i] += src[6 * (i - from) + c];
        };
        add(from, static_cast<std::size_t>(gap_lo));
        add(static_cast<std::size_t>(gap_hi), static_cast<std::size_t>(reach[u]));
      }
    }
    for (int t = 0; t < T; ++t)
      max_overlap_ = std::max(max_overlap_, tmax[static_cast<std::size_t>(t)]);
  }
  if constexpr (Record) {
    std::erase_if(contacts_, [](const Contact& c) { return c.i < 0; });
  }
}

namespace {
// True when a wall's stored shear of particle i is not all +0.0, so that leaving contact
// must clear it. The bits, not the values, are tested: a -0.0 is cleared as before.
inline bool history_set(const double* s0, const double* s1, const double* s2, std::size_t i) {
  std::uint64_t a, b, c;
  std::memcpy(&a, s0 + i, sizeof a);
  std::memcpy(&b, s1 + i, sizeof b);
  std::memcpy(&c, s2 + i, sizeof c);
  return (a | b | c) != 0;
}
}  // namespace

void Simulation::build_wall_candidates() {
  const std::size_t n = p_.size();
  wall_near_.resize(cfg_.walls.size());
  const double* r[3] = {ref_[0].data(), ref_[1].data(), ref_[2].data()};
  for (std::size_t w = 0; w < cfg_.walls.size(); ++w) {
    const Wall& wall = cfg_.walls[w];
    WallCandidates& near = wall_near_[w];
    near.surface = wall;
    near.index.clear();  // keeps its capacity: no allocation once grown
    WallHistory& h = wall_hist_[w];
    for (std::size_t i = 0; i < n; ++i) {
      if (p_.flags[i] & kFrozen) continue;
      if (wall_within(wall, r[0][i], r[1][i], r[2][i], p_.radius[i] + cfg_.skin)) {
        near.index.push_back(static_cast<std::int32_t>(i));
      } else if (history_set(h.s0.data(), h.s1.data(), h.s2.data(), i)) {
        // farther than R + skin / 2 now, so out of contact at this evaluation: the full
        // pass would clear it here too
        h.s0[i] = h.s1[i] = h.s2[i] = 0.0;
      }
    }
  }
  wall_near_valid_ = true;
}

template <ContactLaw Law, bool Record>
void Simulation::wall_forces(bool update_history) {
  const std::size_t n = p_.size();
  const ContactParams& cp = cfg_.contact;
  const int T = cfg_.threads;
  const auto nt = static_cast<std::size_t>(T);
  const std::size_t nw = cfg_.walls.size();
  const bool guard = cfg_.guard;
  wall_max_.assign(nt, WallMax{});
  // The candidate lists hold while no particle has moved skin / 2 since the last build (the
  // rebuild test) and the wall has not moved; a recording evaluation (a state read from a
  // file, positions perhaps set by hand) takes the full pass.
  const bool candidates =
      cfg_.wall_candidates && !Record && !force_rebuild_ && ref_[0].size() == n;
  if (candidates && !wall_near_valid_) build_wall_candidates();
  // per wall, the particles its pass visits: its candidates, or all (nullptr)
  wall_visits_.resize(nw);
  wall_pass_index_.assign(nw, nullptr);  // member buffers: no allocation in the step loop
  for (std::size_t w = 0; w < nw; ++w) {
    const bool near =
        candidates && w < wall_near_.size() && same_surface(cfg_.walls[w], wall_near_[w].surface);
    if (near) wall_pass_index_[w] = &wall_near_[w].index;
    wall_visits_[w] = near ? wall_near_[w].index.size() : n;
  }
  // the force sums of wall w in thread t at w * T + t, and the contacts of a recording pass
  auto& partial = wall_partial_;
  partial.assign(nw * nt, WallSums{});
  std::vector<std::vector<Contact>> rec(Record ? nw * nt : 0);
  // raw pointers, hoisted: the loop's stores cannot then make the compiler reload them.
  const double* px = p_.x.data();
  const double* py = p_.y.data();
  const double* pz = p_.z.data();
  const double* rad = p_.radius.data();
  const std::uint32_t* flags = p_.flags.data();
  // One pass over each thread's chunk: gravity, then the walls in order, then the 2-D
  // constraint, so that one parallel region serves them all (three and more regions cost
  // more than the work on a small bed at two threads). Each particle gets its additions in
  // the order of separate passes, and each wall's sums are added thread by thread as they
  // were: the same bits.
  parallel_chunks(T, n, [&](int t, std::size_t b, std::size_t e) {
    const auto ts = static_cast<std::size_t>(t);
    body_forces(b, e);
    for (std::size_t w = 0; w < nw; ++w) {
      const Wall& wall = cfg_.walls[w];
      WallHistory& h = wall_hist_[w];
      const double vwall[3] = {
          wall.kind == WallKind::plane && wall.axis == 0 ? wall.velocity : 0.0,
          wall.kind == WallKind::plane && wall.axis == 1 ? wall.velocity : 0.0,
          wall.kind == WallKind::cylinder || wall.axis == 2 ? wall.velocity : 0.0};
      double* s0 = h.s0.data();
      double* s1 = h.s1.data();
      double* s2 = h.s2.data();
      // Most particles are nowhere near a given wall: for a plane, one coordinate and the
      // radius decide that, before anything else is read
      const bool plane = wall.kind == WallKind::plane;
      const double* q = !plane ? nullptr : wall.axis == 0 ? px : wall.axis == 1 ? py : pz;
      const double qpos = wall.position;
      auto& acc = partial[w * nt + ts];
      const auto visit = [&](std::size_t i) {
        if (flags[i] & kFrozen) return;  // no wall force; its history is never set
        const double R = rad[i];
        ContactInput c;
        if ((plane && std::fabs(q[i] - qpos) > R) ||
            !wall_separation(wall, px[i], py[i], pz[i], R, c.delx, c.dely, c.delz)) {
          // out of contact: its shear history goes; read first, so that the history's
          // cache lines stay clean where nothing touches
          if (history_set(s0, s1, s2, i)) s0[i] = s1[i] = s2[i] = 0.0;
          return;
        }
        c.rsq = c.delx * c.delx + c.dely * c.dely + c.delz * c.delz;
        c.radsum = R;
        c.hertz_a = R;
        c.hertz_b = 1.0;
        c.hertz_den = 1.0;
        c.vr1 = p_.vx[i] - vwall[0];
        c.vr2 = p_.vy[i] - vwall[1];
        c.vr3 = p_.vz[i] - vwall[2];
        c.ws1 = R * p_.wx[i];
        c.ws2 = R * p_.wy[i];
        c.ws3 = R * p_.wz[i];
        c.meff = p_.mass[i];
        c.mu = wall.mu;
        double sh[3] = {s0[i], s1[i], s2[i]};
        const ContactOutput o = contact_force<Law>(cp, c, sh, update_history, cfg_.dt);
        s0[i] = sh[0];
        s1[i] = sh[1];
        s2[i] = sh[2];
        p_.fx[i] += o.fx;
        p_.fy[i] += o.fy;
        p_.fz[i] += o.fz;
        p_.tx[i] -= R * o.tor1;
        p_.ty[i] -= R * o.tor2;
        p_.tz[i] -= R * o.tor3;
        acc[0] += o.fx;
        acc[1] += o.fy;
        acc[2] += o.fz;
        if (guard && R - o.r > wall_max_[ts].overlap)
          wall_max_[ts] = {R - o.r, static_cast<std::int32_t>(i), static_cast<std::int32_t>(w)};
        if constexpr (Record) {
          rec[w * nt + ts].push_back(
              make_contact(static_cast<std::int32_t>(i), -1, static_cast<std::int32_t>(w), c, o));
        }
      };
      if (const std::vector<std::int32_t>* idx = wall_pass_index_[w]) {
        // the candidates among the particles of this chunk, in the order of the full pass:
        // the same sums, bit for bit
        auto k = std::lower_bound(idx->begin(), idx->end(), static_cast<std::int32_t>(b));
        for (; k != idx->end() && static_cast<std::size_t>(*k) < e; ++k)
          visit(static_cast<std::size_t>(*k));
      } else {
        for (std::size_t i = b; i < e; ++i) visit(i);
      }
    }
    planar_constraint(b, e);
  });
  for (std::size_t w = 0; w < nw; ++w) {
    wall_force_[w] = {0, 0, 0};
    for (std::size_t t = 0; t < nt; ++t)
      for (std::size_t a = 0; a < 3; ++a) wall_force_[w][a] += partial[w * nt + t][a];
    if constexpr (Record)
      for (std::size_t t = 0; t < nt; ++t)
        contacts_.insert(contacts_.end(), rec[w * nt + t].begin(), rec[w * nt + t].end());
  }
  max_wall_overlap_ = 0.0;
  max_wall_particle_ = max_wall_ = -1;
  for (std::size_t t = 0; t < nt; ++t)
    if (wall_max_[t].overlap > max_wall_overlap_) {
      max_wall_overlap_ = wall_max_[t].overlap;
      max_wall_particle_ = wall_max_[t].particle;
      max_wall_ = wall_max_[t].wall;
    }
}

void Simulation::body_forces(std::size_t b, std::size_t e) {
  const auto g = cfg_.gravity;
  double* fx = p_.fx.data();
  double* fy = p_.fy.data();
  double* fz = p_.fz.data();
  const double* mass = p_.mass.data();
  const std::uint32_t* flags = p_.flags.data();
  // selects, not a branch, so that the loop vectorises; a frozen grain keeps its force's
  // bits (adding m g * 0 would turn a -0.0 into +0.0)
  for (std::size_t i = b; i < e; ++i) {
    const bool frozen = (flags[i] & kFrozen) != 0;
    const double m = mass[i];
    fx[i] = frozen ? fx[i] : fx[i] + m * g[0];
    fy[i] = frozen ? fy[i] : fy[i] + m * g[1];
    fz[i] = frozen ? fz[i] : fz[i] + m * g[2];
  }
}

// 2-D mode: no force out of the x-z plane, no spin about x or z (frozen grains too). A
// branch, not selects: in 3-D the loop then only reads the flags
void Simulation::planar_constraint(std::size_t b, std::size_t e) {
  const std::uint32_t* flags = p_.flags.data();
  for (std::size_t i = b; i < e; ++i)
    if (flags[i] & kPlanar) {
      p_.fy[i] = 0.0;
      p_.tx[i] = 0.0;
      p_.tz[i] = 0.0;
      p_.vy[i] = 0.0;
      p_.wx[i] = 0.0;
      p_.wz[i] = 0.0;
    }
}

void Simulation::compute_forces(bool update_history) {
  {
    ScopedPhase sp(timers_, Phase::pair);  // pair_forces zeroes the forces first
    const bool hertz = cfg_.contact.law == ContactLaw::hertz;
    if (record_) {
      hertz ? pair_forces<ContactLaw::hertz, true>(update_history)
            : pair_forces<ContactLaw::hooke, true>(update_history);
    } else {
      hertz ? pair_forces<ContactLaw::hertz, false>(update_history)
            : pair_forces<ContactLaw::hooke, false>(update_history);
    }
  }
  {
    ScopedPhase sp(timers_, Phase::walls);  // gravity and the 2-D constraint too
    const bool hertz = cfg_.contact.law == ContactLaw::hertz;
    if (record_) {
      hertz ? wall_forces<ContactLaw::hertz, true>(update_history)
            : wall_forces<ContactLaw::hooke, true>(update_history);
    } else {
      hertz ? wall_forces<ContactLaw::hertz, false>(update_history)
            : wall_forces<ContactLaw::hooke, false>(update_history);
    }
  }
  record_ = false;
  check_guard();
}

void Simulation::check_guard() const {
  if (!cfg_.guard) return;
  if (max_wall_overlap_ > cfg_.max_overlap && max_wall_overlap_ >= max_overlap_) {
    const auto w = static_cast<std::size_t>(max_wall_);
    std::ostringstream m;
    m << "step " << step_ << ": overlap " << max_wall_overlap_ << " d_p between particle id "
      << p_.id[static_cast<std::size_t>(max_wall_particle_)] << " and wall "
      << (cfg_.walls[w].name.empty() ? std::to_string(w) : "'" + cfg_.walls[w].name + "'")
      << " exceeds the guard " << cfg_.max_overlap
      << " d_p (time step too large for the stiffness, or a grain driven into the wall)";
    throw SimulationError(m.str());
  }
  if (max_overlap_ > cfg_.max_overlap) {
    // the pair with the largest overlap: the positions are those of the force evaluation
    const auto& nb = nlist_.rows();
    const Box& box = cfg_.box;
    double worst = -1;
    std::size_t wi = 0, wj = 0;
    for (std::size_t i = 0; i + 1 < nb.offsets.size(); ++i)
      for (std::int32_t k = nb.offsets[i]; k < nb.offsets[i + 1]; ++k) {
        const auto j = static_cast<std::size_t>(nb.j[static_cast<std::size_t>(k)]);
        const double dx = separation(p_.x[i], p_.x[j], box.length(0), box.periodic[0]);
        const double dy = separation(p_.y[i], p_.y[j], box.length(1), box.periodic[1]);
        const double dz = separation(p_.z[i], p_.z[j], box.length(2), box.periodic[2]);
        const double ov = p_.radius[i] + p_.radius[j] - std::sqrt(dx * dx + dy * dy + dz * dz);
        if (ov > worst) {
          worst = ov;
          wi = i;
          wj = j;
        }
      }
    std::ostringstream m;
    m << "step " << step_ << ": overlap " << max_overlap_ << " d_p between particles id "
      << p_.id[wi] << " and id " << p_.id[wj] << " exceeds the guard " << cfg_.max_overlap
      << " d_p (time step too large for the stiffness, or particles inserted overlapping)";
    throw SimulationError(m.str());
  }
}

namespace {
void kick(const IntegratorLoops& f, Particles& p, std::size_t b, std::size_t e, double dtf) {
  f.kick_linear(p.vx.data(), p.vy.data(), p.vz.data(), p.fx.data(), p.fy.data(), p.fz.data(),
                p.mass.data(), p.flags.data(), b, e, dtf);
  f.kick_angular(p.wx.data(), p.wy.data(), p.wz.data(), p.tx.data(), p.ty.data(), p.tz.data(),
                 p.mass.data(), p.radius.data(), p.flags.data(), b, e, dtf / kInertia);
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
  const bool check = !force_rebuild_ && ref_[0].size() == n;
  const double thr = 0.25 * cfg_.skin * cfg_.skin;
  moved_.assign(static_cast<std::size_t>(cfg_.threads), 0);  // allocates only the first time
  parallel_chunks(cfg_.threads, n, [&](int t, std::size_t b, std::size_t e) {
    kick(f, p_, b, e, dtf);
    if (check)
      moved_[static_cast<std::size_t>(t)] = f.drift_check(
          p_.x.data(), p_.y.data(), p_.z.data(), p_.vx.data(), p_.vy.data(), p_.vz.data(),
          ref_[0].data(), ref_[1].data(), ref_[2].data(), b, e, dtv, thr);
    else
      f.drift(p_.x.data(), p_.y.data(), p_.z.data(), p_.vx.data(), p_.vy.data(),
              p_.vz.data(), b, e, dtv);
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
    ScopedPhase sp(timers_, Phase::neighbor);
    rebuild();
  }
  compute_forces(false);
  setup_done_ = true;
}

void Simulation::step() {
  if (!setup_done_) setup();
  {
    ScopedPhase sp(timers_, Phase::integrate);
    initial_integrate();
  }
  {
    ScopedPhase sp(timers_, Phase::neighbor);
    if (needs_rebuild()) rebuild();
  }
  compute_forces(true);
  {
    ScopedPhase sp(timers_, Phase::integrate);
    final_integrate();
  }
  ++step_;
  time_ += cfg_.dt;
}

void Simulation::run(std::int64_t steps) {
  for (std::int64_t s = 0; s < steps; ++s) step();
}

void Simulation::evaluate_contacts() {
  if (force_rebuild_ || !setup_done_) {
    ScopedPhase sp(timers_, Phase::neighbor);
    rebuild();
  }
  // the history is evaluated on a copy (the Coulomb rescale would change it); the particle
  // forces are those of this evaluation, so that contacts and residual accelerations agree
  NeighborRows saved = nlist_.rows();
  std::vector<WallHistory> saved_walls = wall_hist_;
  record_ = true;
  compute_forces(false);
  nlist_.rows() = std::move(saved);
  wall_hist_ = std::move(saved_walls);
}

std::array<double, 2> Simulation::kinetic_energy(const Particles& p, std::size_t i) {
  const double m = p.mass[i];
  const double v2 = p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i];
  const double w2 = p.wx[i] * p.wx[i] + p.wy[i] * p.wy[i] + p.wz[i] * p.wz[i];
  return {0.5 * m * v2, 0.5 * kInertia * m * p.radius[i] * p.radius[i] * w2};
}

double mobile_kinetic_energy(const Particles& p, bool translational_only) {
  double e = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.flags[i] & kFrozen) continue;
    const auto k = Simulation::kinetic_energy(p, i);
    e += translational_only ? k[0] : k[0] + k[1];
  }
  return e;
}

EnergyHolder most_energetic(const Particles& p, bool translational_only) {
  double total = 0, best = -1, best_tr = 0, best_rot = 0;
  EnergyHolder h;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.flags[i] & kFrozen) continue;
    const auto [tr, rot] = Simulation::kinetic_energy(p, i);
    const double read = translational_only ? tr : tr + rot;
    total += read;
    if (read > best) {
      best = read;
      best_tr = tr;
      best_rot = rot;
      h.index = i;
    }
  }
  if (best > 0 && total > 0) {
    h.share = best / total;
    h.rotational_share = best_rot / (best_tr + best_rot);
  }
  return h;
}

std::size_t mobile_count(const Particles& p) {
  std::size_t c = 0;
  for (auto f : p.flags) c += !(f & kFrozen);
  return c;
}

}  // namespace forceline::core
