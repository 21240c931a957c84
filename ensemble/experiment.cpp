#include "ensemble/experiment.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "ensemble/model_config.hpp"

namespace forceline::ensemble {

namespace {

std::pair<double, double> read_range(io::JsonReader& r, const std::string& key) {
  const auto v = r.numbers(key, 2);
  if (!(v[1] > v[0])) r.fail(key, "expected [lo, hi] with hi > lo");
  return {v[0], v[1]};
}

std::pair<double, double> read_range(io::JsonReader& r, const std::string& key,
                                     std::pair<double, double> fallback) {
  if (!r.has(key)) {
    r.mark_read(key);
    return fallback;
  }
  return read_range(r, key);
}

core::Region read_region(io::JsonReader& r, bool planar) {
  core::Region g;
  const std::string shape = r.choice("shape", {"cuboid", "cylinder", "annulus"}, "cuboid");
  const auto z = read_range(r, "z");
  g.lo[2] = z.first;
  g.hi[2] = z.second;
  if (shape == "cuboid") {
    g.shape = core::RegionShape::cuboid;
    const auto x = read_range(r, "x");
    const auto y = planar ? read_range(r, "y", {-0.5, 0.5}) : read_range(r, "y");
    g.lo[0] = x.first;
    g.hi[0] = x.second;
    g.lo[1] = y.first;
    g.hi[1] = y.second;
  } else {
    if (planar) r.fail("shape", "a 2-D experiment deposits from a thin cuboid");
    g.shape = shape == "cylinder" ? core::RegionShape::cylinder : core::RegionShape::annulus;
    const auto c = r.numbers("centre", 2, {0, 0});
    g.cx = c[0];
    g.cy = c[1];
    g.r_out = r.positive("radius");
    if (g.shape == core::RegionShape::annulus) {
      g.r_in = r.positive("inner_radius");
      if (!(g.r_in < g.r_out)) r.fail("inner_radius", "must be smaller than radius");
    } else {
      r.mark_read("inner_radius");
      if (r.has("inner_radius")) r.fail("inner_radius", "only an annulus has an inner radius");
    }
    g.lo[0] = g.cx - g.r_out;
    g.hi[0] = g.cx + g.r_out;
    g.lo[1] = g.cy - g.r_out;
    g.hi[1] = g.cy + g.r_out;
  }
  r.finish();
  return g;
}

bool inside_box(const core::Box& b, const double lo[3], const double hi[3]) {
  for (std::size_t a = 0; a < 3; ++a) {
    if (b.periodic[a]) continue;  // a periodic axis wraps
    if (lo[a] < b.lo[a] - 1e-9 || hi[a] > b.hi[a] + 1e-9) return false;
  }
  return true;
}

}  // namespace

Experiment read_experiment(const std::string& path) {
  return read_experiment(io::load_json_file(path), path);
}

Experiment read_experiment(const nlohmann::json& j, const std::string& path) {
  Experiment e;
  e.file = path;
  e.source = j;
  io::JsonReader r(j, path);
  e.name = r.string("name", "experiment");
  e.geometry = r.choice("geometry", {"pile", "silo", "cylindrical_silo", "bed"}, "bed");
  e.scale = r.positive("scale", 1.0);
  const std::int64_t dim = r.integer("dimension", 3);
  if (dim != 2 && dim != 3) r.fail("dimension", "must be 2 or 3");
  e.planar = dim == 2;
  const std::int64_t seed = r.integer("seed", 1);
  if (seed < 0) r.fail("seed", "must be >= 0");
  e.seed = static_cast<std::uint64_t>(seed);
  e.model = read_simulation_config(r);
  if (e.planar) {
    if (e.model.box.periodic[1]) r.fail("box", "a 2-D experiment cannot be periodic in y");
    if (!(e.model.box.lo[1] <= -0.6 && e.model.box.hi[1] >= 0.6))
      r.fail("box",
             "a 2-D experiment's box must contain the plane y = 0 with room for the grains (y from "
             "<= -0.6 to >= 0.6)");
  }
  // walls must not coincide and planes must lie in the box
  for (std::size_t a = 0; a < e.model.walls.size(); ++a) {
    const auto& w = e.model.walls[a];
    if (w.kind == core::WallKind::plane) {
      const auto ax = static_cast<std::size_t>(w.axis);
      if (w.position < e.model.box.lo[ax] || w.position > e.model.box.hi[ax])
        r.fail("walls/" + std::to_string(a) + "/position", "plane wall outside the box");
    }
    for (std::size_t b = a + 1; b < e.model.walls.size(); ++b) {
      const auto& u = e.model.walls[b];
      const bool same_plane = w.kind == core::WallKind::plane && u.kind == core::WallKind::plane &&
                              w.axis == u.axis && std::fabs(w.position - u.position) < 1.0;
      const bool same_cyl = w.kind == core::WallKind::cylinder &&
                            u.kind == core::WallKind::cylinder &&
                            std::fabs(w.radius - u.radius) < 1.0 && w.cx == u.cx && w.cy == u.cy;
      if (same_plane || same_cyl)
        r.fail("walls/" + std::to_string(b),
               "overlaps wall " + std::to_string(a) + " (closer than one diameter)");
    }
  }

  if (r.has("bumpy_base")) {
    io::JsonReader b = r.object("bumpy_base");
    BumpyBase base;
    base.top = b.number("top", 0.0);
    base.diameter = b.positive("diameter", 1.0);
    base.disk_radius = b.non_negative("disk_radius", 0.0);
    const auto x = read_range(b, "x", {e.model.box.lo[0], e.model.box.hi[0]});
    const auto y = read_range(b, "y", {e.model.box.lo[1], e.model.box.hi[1]});
    base.x0 = x.first;
    base.x1 = x.second;
    base.y0 = y.first;
    base.y1 = y.second;
    if (base.top - base.diameter < e.model.box.lo[2])
      b.fail("top", "the base's spheres reach below the box");
    b.finish();
    e.base = base;
  }
  if (r.has("bumpy_side_walls")) {
    for (io::JsonReader w : r.array_of_objects("bumpy_side_walls")) {
      BumpySideWall s;
      s.inner = w.number("inner");
      const std::int64_t side = w.integer("side");
      if (side != 1 && side != -1)
        w.fail("side", "must be +1 (wall on the right) or -1 (on the left)");
      s.side = static_cast<int>(side);
      s.diameter = w.positive("diameter", 1.0);
      const auto y = read_range(w, "y", {e.model.box.lo[1], e.model.box.hi[1]});
      const auto z = read_range(w, "z");
      s.y0 = y.first;
      s.y1 = y.second;
      s.z0 = z.first;
      s.z1 = z.second;
      w.finish();
      e.side_walls.push_back(s);
    }
  }
  {
    io::JsonReader d = r.object("deposition");
    io::JsonReader reg = d.object("region");
    e.deposition.region = read_region(reg, e.planar);
    e.deposition.planar = e.planar;
    e.deposition.solid_fraction = d.positive("solid_fraction");
    if (e.deposition.solid_fraction > 0.5)
      d.fail("solid_fraction", "random placement cannot exceed ~0.5 (2-D: ~0.5 area fraction)");
    const auto dm = d.numbers("diameter", 2, {0.8, 1.2});
    if (!(dm[0] > 0) || dm[1] < dm[0])
      d.fail("diameter", "expected [dmin, dmax] with 0 < dmin <= dmax");
    e.deposition.d_min = dm[0];
    e.deposition.d_max = dm[1];
    e.deposition.count = d.integer("count");
    if (e.deposition.count < 1) d.fail("count", "must be >= 1");
    if (d.has("level_off")) {
      io::JsonReader l = d.object("level_off");
      e.level_window = l.positive("window");
      e.level_growth = l.positive("growth", 0.01);
      e.level_start = l.non_negative("start", 0.0);
      l.finish();
    }
    d.finish();
    const auto& g = e.deposition.region;
    if (!inside_box(e.model.box, g.lo.data(), g.hi.data()))
      d.fail("region", "the deposition region is not inside the box");
  }
  if (r.has("deletion")) {
    io::JsonReader d = r.object("deletion");
    core::DeletionRule rule;
    if (d.has("radius")) {
      rule.radial = true;
      rule.radius = d.positive("radius");
    } else {
      d.mark_read("radius");
    }
    const auto c = d.numbers("centre", 2, {0, 0});
    rule.cx = c[0];
    rule.cy = c[1];
    rule.z_below = d.number("z_below", -1e300);
    d.finish();
    e.deletion = rule;
  }
  if (r.has("stop")) {
    io::JsonReader s = r.object("stop");
    e.static_threshold = s.positive("threshold", 1e-10);
    e.static_window = s.positive("window", 1.0);
    e.max_time = s.positive("max_time", 1000.0);
    e.static_translational_only = s.choice("energy", static_energy_names(),
                                           static_energy_name(false)) == static_energy_name(true);
    e.file_translational_only = e.static_translational_only;
    e.check_interval = s.positive("check_interval", 0.01);
    if (e.check_interval < e.model.dt) s.fail("check_interval", "must be at least one time step");
    s.finish();
  }
  if (r.has("stages")) {
    for (io::JsonReader st : r.array_of_objects("stages")) {
      io::JsonReader l = st.object("lift");
      LiftStage lift;
      lift.wall = l.string("wall");
      lift.velocity = l.positive("velocity", 0.8);
      const auto it = std::find_if(e.model.walls.begin(), e.model.walls.end(),
                                   [&](const core::Wall& w) { return w.name == lift.wall; });
      if (it == e.model.walls.end() || it->kind != core::WallKind::cylinder)
        l.fail("wall", "no cylinder wall named '" + lift.wall + "'");
      if (!std::isfinite(it->zlo)) l.fail("wall", "the lifted tube needs a finite zlo (its rim)");
      l.finish();
      st.finish();
      e.lifts.push_back(lift);
    }
  }
  if (r.has("snapshots")) {
    io::JsonReader s = r.object("snapshots");
    if (s.has("every") == s.has("times")) s.fail("give either 'every' or 'times'");
    if (s.has("every")) {
      e.snapshot_every = s.positive("every");
    } else {
      s.mark_read("times");
      const auto& t = s.json().at("times");
      if (!t.is_array() || t.empty()) s.fail("times", "expected a non-empty array of times");
      for (const auto& v : t) {
        if (!v.is_number()) s.fail("times", "expected numbers");
        const double x = v.get<double>();
        if (!(x >= 0) || (!e.snapshot_times.empty() && !(x > e.snapshot_times.back())))
          s.fail("times", "times must be >= 0 and increasing");
        e.snapshot_times.push_back(x);
      }
    }
    s.finish();
  }
  const auto axis = r.numbers("axis", 2, {0, 0});
  e.axis_x = axis[0];
  e.axis_y = axis[1];
  r.finish();
  validate_time_step(e.model, e.deposition.d_min * e.deposition.d_min * e.deposition.d_min, path);
  return e;
}

const char* static_energy_name(bool translational_only) {
  return translational_only ? "translational" : "total";
}

const std::vector<std::string>& static_energy_names() {
  static const std::vector<std::string> names{static_energy_name(false), static_energy_name(true)};
  return names;
}

bool is_static_energy_name(const std::string& name) {
  const auto& n = static_energy_names();
  return std::find(n.begin(), n.end(), name) != n.end();
}

std::string static_energy_names_text() {
  std::string s;
  for (const auto& n : static_energy_names()) s += (s.empty() ? "" : " or ") + n;
  return s;
}

namespace {
// The criterion a checkpoint's static window was measured with ("" before it was
// recorded: the experiment file's, there being no --stop-energy then).
std::string measured_energy(const Experiment& e, const RunProgress& g) {
  return g.static_energy.empty() ? static_energy_name(e.file_translational_only) : g.static_energy;
}
// Stopped by a time limit that this run raises: it goes on (RealisationRunner).
bool revived_by_time_limit(const Experiment& e, const RunProgress& g, double time) {
  return g.finished && g.time_limited && time < e.max_time;
}
}  // namespace

std::string static_energy_change_refusal(const Experiment& e, const RunProgress& g, double time) {
  const std::string was = measured_energy(e, g);
  const std::string now = static_energy_name(e.static_translational_only);
  if (was == now || revived_by_time_limit(e, g, time)) return "";
  // the options that keep the criterion it was measured with: none where that is the
  // experiment's own
  const bool was_file = was == static_energy_name(e.file_translational_only);
  const std::string keep =
      was_file ? "--max-time T without --stop-energy" : "--max-time T --stop-energy " + was;
  const std::string change =
      "a later --max-time" + std::string(now == static_energy_name(e.file_translational_only)
                                             ? " without --stop-energy"
                                             : " and --stop-energy " + now);
  std::ostringstream m;
  m << "its checkpoint (t = " << time << ") was written under the " << was
    << " kinetic energy criterion, and a realisation changes criterion only where a time limit "
       "stopped it (otherwise its state would depend on when the checkpoint happened to be "
       "written): run it on under the "
    << was << " one to a time limit first (" << keep << "), then continue it with " << change;
  return m.str();
}

std::uint64_t realisation_seed(std::uint64_t s, std::int64_t k) {
  // splitmix64 applied to seed * 2^32 + k: independent streams for every realisation
  std::uint64_t z = s * 0x100000000ull + static_cast<std::uint64_t>(k) + 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

core::Particles initial_particles(const Experiment& e, std::int64_t& next_id) {
  core::Particles p;
  // a lattice over the whole of a periodic y tiles the period (no seam where it wraps)
  const core::Box& box = e.model.box;
  const auto whole_period = [&](double y0, double y1) {
    return !e.planar && box.periodic[1] && y0 == box.lo[1] && y1 == box.hi[1];
  };
  if (e.base)
    core::add_bumpy_base(p, e.base->top, e.base->x0, e.base->x1, e.base->y0, e.base->y1,
                         e.base->disk_radius, e.planar, next_id, e.base->diameter, 2,
                         whole_period(e.base->y0, e.base->y1));
  for (const auto& w : e.side_walls)
    core::add_bumpy_side_wall(p, w.inner, w.side, w.y0, w.y1, w.z0, w.z1, e.planar, next_id,
                              w.diameter, 2, whole_period(w.y0, w.y1));
  return p;
}

namespace {
core::Simulation make_simulation(const Experiment& e, std::int64_t& next_id) {
  return core::Simulation(e.model, initial_particles(e, next_id));
}

// Kinetic energy per mobile grain as the static test reads it (e.static_translational_only).
double static_energy_per_grain(const Experiment& e, const core::Simulation& sim) {
  const std::size_t mobile = sim.mobile_count();
  return mobile > 0 ? sim.kinetic_energy(e.static_translational_only) / static_cast<double>(mobile)
                    : 0.0;
}

// Which grain holds the most kinetic energy, for the message of a run that ended not
// static: a single grain often holds the criterion open (core::most_energetic).
std::string most_energetic_grain(const core::Particles& p, bool translational_only) {
  const auto h = core::most_energetic(p, translational_only);
  if (h.share <= 0) return "";
  const std::size_t k = h.index;
  std::ostringstream m;
  m.precision(3);
  m << "; " << 100 * h.share << " % of it in grain id " << p.id[k] << " at (" << p.x[k] << ", "
    << p.y[k] << ", " << p.z[k] << "), " << 100 * h.rotational_share << " % of that rotational";
  // one grain spinning or rolling in place: the undamped modes of the law
  // (docs/DEPOSITION.md); the translational test waits only on the second
  if (!translational_only && h.share >= 0.5 && h.rotational_share >= 0.5)
    m << " (a grain spinning or rolling in place, which the contact law never stops: "
         "`--max-time T --stop-energy translational` goes on under the translational test, "
         "which ends a spin about the contact line but not a roll in a groove: "
         "docs/DEPOSITION.md)";
  return m.str();
}
// The end of the message of a run that lost grains below the box (nothing where a base
// holds every grain).
std::string fallen_note(const RunProgress& g) {
  if (g.fallen == 0) return "";
  return "; " + std::to_string(g.fallen) +
         " grains fell below the box (through a gap in the base?) and were removed";
}

}  // namespace

RealisationRunner::RealisationRunner(const Experiment& e, std::int64_t index)
    : e_(e),
      index_(index),
      seed_(realisation_seed(e.seed, index)),
      sim_([&] {
        std::int64_t id = 1;
        return make_simulation(e, id);
      }()),
      dep_(e.deposition, seed_) {
  std::int64_t id = 1;
  for (auto v : sim_.particles().id) id = std::max(id, v + 1);
  dep_.set_next_id(id);
  check_steps_ = std::max<std::int64_t>(1, std::llround(e.check_interval / e.model.dt));
  progress_.static_energy = static_energy_name(e.static_translational_only);
}

RealisationRunner::RealisationRunner(const Experiment& e, std::int64_t index, core::Simulation sim,
                                     core::Depositor dep, RunProgress progress)
    : e_(e),
      index_(index),
      seed_(realisation_seed(e.seed, index)),
      sim_(std::move(sim)),
      dep_(std::move(dep)),
      progress_(std::move(progress)),
      resumed_(true) {
  check_steps_ = std::max<std::int64_t>(1, std::llround(e.check_interval / e.model.dt));
  // stopped by an earlier time limit and resumed under a later one (`forceline run
  // --max-time`): the run goes on from the check point it stopped at, as one that never
  // had the earlier limit would have
  const std::string refusal = static_energy_change_refusal(e, progress_, sim_.time());
  if (!refusal.empty())
    throw std::invalid_argument("realisation " + std::to_string(index) + ": " + refusal);
  const bool revived = revived_by_time_limit(e, progress_, sim_.time());
  if (revived) {
    progress_.finished = false;
    progress_.time_limited = false;
    progress_.message.clear();
  }
  // ... and under the other static criterion (`--stop-energy`), from that check point on:
  // the window the earlier one measured says nothing of the new one
  const std::string was = measured_energy(e, progress_);
  progress_.static_energy = static_energy_name(e.static_translational_only);
  if (was != progress_.static_energy) {
    progress_.static_energy_since = sim_.time();
    progress_.below_since = -1;
  }
}

bool RealisationRunner::check() {
  RunProgress& g = progress_;
  const double t = sim_.time();
  if (g.stage == 0 && !g.pouring_done) {
    dep_.update_release(sim_);
    if (!dep_.done()) dep_.step(sim_);
  } else {
    dep_.update_release(sim_);
  }
  if (e_.deletion) g.removed += static_cast<std::int64_t>(core::apply_deletion(sim_, *e_.deletion));
  if (const auto fallen = static_cast<std::int64_t>(core::remove_fallen_below_box(sim_))) {
    g.removed += fallen;
    g.fallen += fallen;
  }
  const auto mobile = static_cast<std::int64_t>(sim_.mobile_count());
  if (g.stage == 0 && !g.pouring_done && e_.level_window > 0 && t >= e_.level_start &&
      t - g.level_time >= e_.level_window) {
    // piles: pour until the retained count grows by less than level_growth over a window;
    // the first window opens at level_start, so grains bouncing off a bare base early on
    // (a falling count) cannot end the pour
    if (g.level_count > 0 && mobile < static_cast<double>(g.level_count) * (1 + e_.level_growth))
      g.pouring_done = true;
    g.level_time = t;
    g.level_count = mobile;
  }
  const bool insertion_done = dep_.done() || g.pouring_done;
  if (insertion_done && !g.pouring_done) g.pouring_done = true;
  last_ke_ = static_energy_per_grain(e_, sim_);

  if (g.lifting) {
    // the lift ends when the rim has left the grains (above every mobile particle's top)
    auto& walls = sim_.walls();
    const auto& lift = e_.lifts[static_cast<std::size_t>(g.stage - 1)];
    auto it = std::find_if(walls.begin(), walls.end(),
                           [&](const core::Wall& w) { return w.name == lift.wall; });
    double top = -1e300;
    const auto& p = sim_.particles();
    for (std::size_t i = 0; i < p.size(); ++i)
      if (!(p.flags[i] & core::kFrozen)) top = std::max(top, p.z[i] + p.radius[i]);
    if (it->zlo > top) {
      it->velocity = 0.0;
      g.lifting = false;
      g.below_since = -1;
    }
  }
  // At rest while grains still to be inserted wait for the deposition region to drain: the
  // grains in it are at rest too (the heap has grown into the region), so nothing will
  // drain it and the run would idle to max_time. Timed with the static window, then ended
  // as not static (the region scan only runs while the energy is below the threshold).
  const bool at_rest = !g.lifting && last_ke_ < e_.static_threshold && mobile > 0;
  const bool stalled = !insertion_done && at_rest && dep_.region_occupied(sim_);
  if ((insertion_done && at_rest) || stalled) {
    if (g.below_since < 0) g.below_since = t;
    const bool window_full = t - g.below_since >= e_.static_window - 1e-12;
    if (window_full && stalled) {
      g.finished = true;
      g.is_static = false;
      std::ostringstream m;
      m << "deposition stalled at t = " << t << ": " << dep_.inserted() << " of "
        << e_.deposition.count << " grains inserted, the last fill at t = "
        << dep_.last_insert_time() << ", and for " << e_.static_window
        << " time units every grain at rest (KE per particle " << last_ke_ << " below "
        << e_.static_threshold
        << ") with some in the deposition region, which must drain before the next fill: the "
           "heap has reached the region (raise the region, lower deposition.count or widen "
           "the container): stored as NOT static"
        << fallen_note(g);
      g.message = m.str();
      return true;
    }
    if (window_full) {
      if (g.stage < static_cast<int>(e_.lifts.size())) {
        const auto& lift = e_.lifts[static_cast<std::size_t>(g.stage)];
        for (auto& w : sim_.walls())
          if (w.name == lift.wall) w.velocity = lift.velocity;
        ++g.stage;
        g.lifting = true;
        g.below_since = -1;
      } else {
        g.finished = true;
        g.is_static = true;
        std::ostringstream m;
        m << "static: " << (e_.static_translational_only ? "translational " : "")
          << "kinetic energy per mobile particle below " << e_.static_threshold << " m_p g d_p for "
          << e_.static_window << " time units (t = " << t << ")";
        if (g.static_energy_since > 0)
          m << ", measured from t = " << g.static_energy_since
            << ", where a time limit had stopped the run under the other criterion";
        m << fallen_note(g);
        g.message = m.str();
        return true;
      }
    }
  } else {
    g.below_since = -1;
  }
  if (t >= e_.max_time) {
    g.finished = true;
    g.is_static = false;
    g.time_limited = true;
    std::ostringstream m;
    m << "time limit " << e_.max_time << " reached before the static state ("
      << (e_.static_translational_only ? "translational " : "") << "KE per particle " << last_ke_
      << ", threshold " << e_.static_threshold
      << most_energetic_grain(sim_.particles(), e_.static_translational_only)
      << "): stored as NOT static" << fallen_note(g);
    g.message = m.str();
    return true;
  }
  return false;
}

RealisationResult RealisationRunner::run(const CheckFn& on_check) {
  const auto t0 = std::chrono::steady_clock::now();
  while (!progress_.finished) {
    if (!resumed_ && check()) break;
    resumed_ = false;
    if (on_check && !on_check(*this)) break;
    sim_.run(check_steps_);
  }
  RealisationResult r;
  r.is_static = progress_.is_static;
  r.message = progress_.message;
  r.time = sim_.time();
  r.steps = sim_.step_count();
  r.inserted = dep_.inserted();
  r.removed = progress_.removed;
  r.retained = static_cast<std::int64_t>(sim_.mobile_count());
  r.ke_per_particle = last_ke_;
  r.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

std::string RealisationRunner::status_line() const {
  const char* phase = progress_.finished        ? (progress_.is_static ? "static" : "stopped")
                      : progress_.lifting       ? "lifting tube"
                      : !progress_.pouring_done ? "depositing"
                                                : "settling";
  // the energy now (not the last check's: right after a resume there has been none, and a
  // zero there read as a static state)
  const std::size_t mobile = sim_.mobile_count();
  const double ke = static_energy_per_grain(e_, sim_);
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "realisation %lld | %s | inserted %lld/%lld | retained %zu | t = %.2f | KE/N = "
                "%.2e (static < %.0e)",
                static_cast<long long>(index_), phase, static_cast<long long>(dep_.inserted()),
                static_cast<long long>(e_.deposition.count), mobile, sim_.time(), ke,
                e_.static_threshold);
  return buf;
}

}  // namespace forceline::ensemble
