#include "ensemble/realisation_runner.hpp"

#include "core/static_state.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace forceline::ensemble {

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

void RealisationRunner::insert_and_delete() {
  RunProgress& g = progress_;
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
}

void RealisationRunner::level_off(double t, std::int64_t mobile) {
  RunProgress& g = progress_;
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
}

void RealisationRunner::end_lift_when_clear() {
  RunProgress& g = progress_;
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

bool RealisationRunner::static_test(double t, std::int64_t mobile, bool insertion_done) {
  RunProgress& g = progress_;
  // At rest while grains still to be inserted wait for the deposition region to drain: the
  // grains in it are at rest too (the heap has grown into the region), so nothing will
  // drain it and the run would idle to max_time. Timed with the static window, then ended
  // as not static (the region scan only runs while the energy is below the threshold).
  const bool at_rest = !g.lifting && last_ke_ < e_.static_threshold && mobile > 0;
  const bool stalled = !insertion_done && at_rest && dep_.region_occupied(sim_);
  // core's test, its window start kept in the progress (checkpointed)
  core::StaticStateDetector detector(e_.static_threshold, e_.static_window);
  detector.set_below_since(g.below_since);
  const bool window_full =
      detector.update(t, last_ke_, !g.lifting && mobile > 0 && (insertion_done || stalled));
  g.below_since = detector.below_since();
  if (!window_full) return false;
  if (stalled) {
    g.finished = true;
    g.is_static = false;
    std::ostringstream m;
    m << "deposition stalled at t = " << t << ": " << dep_.inserted() << " of "
      << e_.deposition.count << " grains inserted, the last fill at t = " << dep_.last_insert_time()
      << ", and for " << e_.static_window << " time units every grain at rest (KE per particle "
      << last_ke_ << " below " << e_.static_threshold
      << ") with some in the deposition region, which must drain before the next fill: the "
         "heap has reached the region (raise the region, lower deposition.count or widen "
         "the container): stored as NOT static"
      << fallen_note(g);
    g.message = m.str();
    return true;
  }
  if (g.stage < static_cast<int>(e_.lifts.size())) {
    const auto& lift = e_.lifts[static_cast<std::size_t>(g.stage)];
    for (auto& w : sim_.walls())
      if (w.name == lift.wall) w.velocity = lift.velocity;
    ++g.stage;
    g.lifting = true;
    g.below_since = -1;
    return false;
  }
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

bool RealisationRunner::time_limit(double t) {
  RunProgress& g = progress_;
  if (t < e_.max_time) return false;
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

bool RealisationRunner::check() {
  RunProgress& g = progress_;
  const double t = sim_.time();
  insert_and_delete();
  const auto mobile = static_cast<std::int64_t>(sim_.mobile_count());
  level_off(t, mobile);
  const bool insertion_done = dep_.done() || g.pouring_done;
  if (insertion_done && !g.pouring_done) g.pouring_done = true;
  last_ke_ = static_energy_per_grain(e_, sim_);
  if (g.lifting) end_lift_when_clear();
  return static_test(t, mobile, insertion_done) || time_limit(t);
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
