#include "core/simulation.hpp"

#include "core/pair_rows.hpp"
#include "core/parallel_chunks.hpp"

#include <omp.h>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>

// The force evaluation of a step: the pair loop over the neighbour list (threaded by row
// ranges), the walls with gravity and the 2-D constraint, and the overlap guard.
namespace forceline::core {

void Simulation::pack_particles(std::size_t begin, std::size_t end) {
  const auto pack = [this](std::size_t i) {
    ws_.packed_pos[i] = {p_.x[i], p_.y[i], p_.z[i], p_.radius[i]};
    ws_.packed_motion[i] = {p_.vx[i], p_.vy[i], p_.vz[i],   p_.wx[i],
                            p_.wy[i], p_.wz[i], p_.mass[i], (p_.flags[i] & kFrozen) ? 1.0 : 0.0};
  };
  const NeighborRows& nb = st_.nlist.rows();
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
  if constexpr (Record) diag_.contacts.assign(st_.nlist.rows().pairs(), Contact{-1, -1, -1});
  diag_.max_overlap = 0.0;
  if (ws_.pair_blocks.size() < static_cast<std::size_t>(T))
    ws_.pair_blocks.resize(static_cast<std::size_t>(T));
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
  ws_.packed_pos.resize(n);  // allocates only when the particles grow
  ws_.packed_motion.resize(n);
  NeighborRows& nb = st_.nlist.rows();
  const PairRowsView view{p_.fx.data(),
                          p_.fy.data(),
                          p_.fz.data(),
                          p_.tx.data(),
                          p_.ty.data(),
                          p_.tz.data(),
                          cfg_.contact,
                          cfg_.dt,
                          {cfg_.box.length(0), cfg_.box.length(1), cfg_.box.length(2)},
                          ws_.packed_pos.data(),
                          ws_.packed_motion.data(),
                          nb.offsets.data(),
                          nb.j.data(),
                          nb.live.data(),
                          nb.image.data(),
                          nb.s0.data(),
                          nb.s1.data(),
                          nb.s2.data(),
                          diag_.contacts.data()};
  if (T == 1) {
    clear(0, n);
    pack_particles(0, n);
    rows(view, 0, n, ws_.pair_blocks[0].block, n, nullptr, update_history, diag_.max_overlap);
  } else {
    if (static_cast<int>(ws_.thread_buf.size()) < T)
      ws_.thread_buf.resize(static_cast<std::size_t>(T));
    // per-thread overlap maxima in member buffers: no allocation in the step loop
    ws_.thread_max_ov.assign(static_cast<std::size_t>(T), 0.0);
    double* tmax = ws_.thread_max_ov.data();
    const auto part = st_.nlist.row_partition();
    const auto reach = st_.nlist.partition_reach();
#pragma omp parallel num_threads(T)
    {
      const auto t = static_cast<std::size_t>(omp_get_thread_num());
      // thread t writes its own particles [part[t], part[t + 1]) directly and buffers what
      // it adds to later threads' particles, [part[t + 1], reach[t]) less the gap its rows
      // write nothing to: only that is cleared and summed, not 6 n values per thread
      const auto split = static_cast<std::size_t>(part[t + 1]);
      auto& buf = ws_.thread_buf[t];
      const std::size_t len = 6 * (static_cast<std::size_t>(reach[t]) - split);
      if (buf.size() < len) buf.resize(len);  // grows only when the partners reach further
      const auto [gap_lo, gap_hi] = st_.nlist.partition_gap(t);
      std::fill(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(6 * (gap_lo - split)), 0.0);
      std::fill(buf.begin() + static_cast<std::ptrdiff_t>(6 * (gap_hi - split)),
                buf.begin() + static_cast<std::ptrdiff_t>(len), 0.0);
      clear(static_cast<std::size_t>(part[t]), split);  // only this thread writes these
      pack_particles(static_cast<std::size_t>(part[t]), split);
#pragma omp barrier  // every thread reads partners packed by others
      rows(view, static_cast<std::size_t>(part[t]), split, ws_.pair_blocks[t].block, split,
           buf.data(), update_history, tmax[t]);
#pragma omp barrier
      // each thread adds the earlier threads' contributions to its own particles, in thread
      // order: deterministic for a fixed thread count
      const auto lo = static_cast<std::size_t>(part[t]);
      const auto hi = static_cast<std::size_t>(part[t + 1]);
      double* f[6] = {p_.fx.data(), p_.fy.data(), p_.fz.data(),
                      p_.tx.data(), p_.ty.data(), p_.tz.data()};
      for (std::size_t u = 0; u < t; ++u) {
        const auto from = static_cast<std::size_t>(part[u + 1]);
        const auto [gap_lo, gap_hi] = st_.nlist.partition_gap(u);
        const double* src = ws_.thread_buf[u].data();
        const auto add = [&](std::size_t b, std::size_t e) {
          for (std::size_t i = std::max(lo, b); i < std::min(hi, e); ++i)
            for (std::size_t c = 0; c < 6; ++c) f[c][i] += src[6 * (i - from) + c];
        };
        add(from, static_cast<std::size_t>(gap_lo));
        add(static_cast<std::size_t>(gap_hi), static_cast<std::size_t>(reach[u]));
      }
    }
    for (int t = 0; t < T; ++t)
      diag_.max_overlap = std::max(diag_.max_overlap, tmax[static_cast<std::size_t>(t)]);
  }
  if constexpr (Record) {
    std::erase_if(diag_.contacts, [](const Contact& c) { return c.i < 0; });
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

// The wall contact law, called out of line as the wall pass called it when the pass shared a
// translation unit with the rest of the simulation: in this smaller unit GCC would inline it
// into the pass (twice its size), a change of the pass's code that no measurement asked for.
template <ContactLaw Law>
[[gnu::noinline]] ContactOutput wall_contact_force(const ContactParams& cp, const ContactInput& c,
                                                   double* shear, bool update_history, double dt) {
  return contact_force<Law>(cp, c, shear, update_history, dt);
}
}  // namespace

void Simulation::build_wall_candidates() {
  const std::size_t n = p_.size();
  ws_.wall_near.resize(cfg_.walls.size());
  const double* r[3] = {st_.reference[0].data(), st_.reference[1].data(), st_.reference[2].data()};
  for (std::size_t w = 0; w < cfg_.walls.size(); ++w) {
    const Wall& wall = cfg_.walls[w];
    WallCandidates& near = ws_.wall_near[w];
    near.surface = wall;
    near.index.clear();  // keeps its capacity: no allocation once grown
    WallHistory& h = st_.wall_hist[w];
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
  ws_.wall_near_valid = true;
}

template <ContactLaw Law, bool Record>
void Simulation::wall_forces(bool update_history) {
  const std::size_t n = p_.size();
  const ContactParams& cp = cfg_.contact;
  const int T = cfg_.threads;
  const auto nt = static_cast<std::size_t>(T);
  const std::size_t nw = cfg_.walls.size();
  const bool guard = cfg_.guard;
  ws_.wall_max.assign(nt, WallMax{});
  // The candidate lists hold while no particle has moved skin / 2 since the last build (the
  // rebuild test) and the wall has not moved; a recording evaluation (a state read from a
  // file, positions perhaps set by hand) takes the full pass.
  const bool candidates =
      cfg_.wall_candidates && !Record && !st_.force_rebuild && st_.reference[0].size() == n;
  if (candidates && !ws_.wall_near_valid) build_wall_candidates();
  // per wall, the particles its pass visits: its candidates, or all (nullptr)
  diag_.wall_visits.resize(nw);
  ws_.wall_pass_index.assign(nw, nullptr);  // member buffers: no allocation in the step loop
  for (std::size_t w = 0; w < nw; ++w) {
    const bool near = candidates && w < ws_.wall_near.size() &&
                      same_surface(cfg_.walls[w], ws_.wall_near[w].surface);
    if (near) ws_.wall_pass_index[w] = &ws_.wall_near[w].index;
    diag_.wall_visits[w] = near ? ws_.wall_near[w].index.size() : n;
  }
  // the force sums of wall w in thread t at w * T + t, and the contacts of a recording pass
  auto& partial = ws_.wall_partial;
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
      WallHistory& h = st_.wall_hist[w];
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
        const ContactOutput o = wall_contact_force<Law>(cp, c, sh, update_history, cfg_.dt);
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
        if (guard && R - o.r > ws_.wall_max[ts].overlap)
          ws_.wall_max[ts] = {R - o.r, static_cast<std::int32_t>(i), static_cast<std::int32_t>(w)};
        if constexpr (Record) {
          rec[w * nt + ts].push_back(
              make_contact(static_cast<std::int32_t>(i), -1, static_cast<std::int32_t>(w), c, o));
        }
      };
      if (const std::vector<std::int32_t>* idx = ws_.wall_pass_index[w]) {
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
    diag_.wall_force[w] = {0, 0, 0};
    for (std::size_t t = 0; t < nt; ++t)
      for (std::size_t a = 0; a < 3; ++a) diag_.wall_force[w][a] += partial[w * nt + t][a];
    if constexpr (Record)
      for (std::size_t t = 0; t < nt; ++t)
        diag_.contacts.insert(diag_.contacts.end(), rec[w * nt + t].begin(), rec[w * nt + t].end());
  }
  diag_.max_wall_overlap = 0.0;
  diag_.max_wall_particle = diag_.max_wall = -1;
  for (std::size_t t = 0; t < nt; ++t)
    if (ws_.wall_max[t].overlap > diag_.max_wall_overlap) {
      diag_.max_wall_overlap = ws_.wall_max[t].overlap;
      diag_.max_wall_particle = ws_.wall_max[t].particle;
      diag_.max_wall = ws_.wall_max[t].wall;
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
    ScopedPhase sp(diag_.timers, Phase::pair);  // pair_forces zeroes the forces first
    const bool hertz = cfg_.contact.law == ContactLaw::hertz;
    if (ws_.record) {
      hertz ? pair_forces<ContactLaw::hertz, true>(update_history)
            : pair_forces<ContactLaw::hooke, true>(update_history);
    } else {
      hertz ? pair_forces<ContactLaw::hertz, false>(update_history)
            : pair_forces<ContactLaw::hooke, false>(update_history);
    }
  }
  {
    ScopedPhase sp(diag_.timers, Phase::walls);  // gravity and the 2-D constraint too
    const bool hertz = cfg_.contact.law == ContactLaw::hertz;
    if (ws_.record) {
      hertz ? wall_forces<ContactLaw::hertz, true>(update_history)
            : wall_forces<ContactLaw::hooke, true>(update_history);
    } else {
      hertz ? wall_forces<ContactLaw::hertz, false>(update_history)
            : wall_forces<ContactLaw::hooke, false>(update_history);
    }
  }
  ws_.record = false;
  check_guard();
}

void Simulation::check_guard() const {
  if (!cfg_.guard) return;
  if (diag_.max_wall_overlap > cfg_.max_overlap && diag_.max_wall_overlap >= diag_.max_overlap) {
    const auto w = static_cast<std::size_t>(diag_.max_wall);
    std::ostringstream m;
    m << "step " << st_.step << ": overlap " << diag_.max_wall_overlap
      << " d_p between particle id " << p_.id[static_cast<std::size_t>(diag_.max_wall_particle)]
      << " and wall "
      << (cfg_.walls[w].name.empty() ? std::to_string(w) : "'" + cfg_.walls[w].name + "'")
      << " exceeds the guard " << cfg_.max_overlap
      << " d_p (time step too large for the stiffness, or a grain driven into the wall)";
    throw SimulationError(m.str());
  }
  if (diag_.max_overlap > cfg_.max_overlap) {
    // the pair with the largest overlap: the positions are those of the force evaluation
    const auto& nb = st_.nlist.rows();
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
    m << "step " << st_.step << ": overlap " << diag_.max_overlap << " d_p between particles id "
      << p_.id[wi] << " and id " << p_.id[wj] << " exceeds the guard " << cfg_.max_overlap
      << " d_p (time step too large for the stiffness, or particles inserted overlapping)";
    throw SimulationError(m.str());
  }
}

}  // namespace forceline::core
