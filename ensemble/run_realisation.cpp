#include "ensemble/run_realisation.hpp"

#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <sstream>

#include "ensemble/checkpoint_file.hpp"
#include "ensemble/measures.hpp"
#include "ensemble/realisation_folder.hpp"
#include "ensemble/realisation_runner.hpp"
#include "ensemble/state_file.hpp"
#include "io/json_reader.hpp"

namespace forceline::ensemble {

namespace fs = std::filesystem;

namespace {

using Status = RealisationOutcome::Status;

// The files of realisation k and what its states record of where they came from.
struct RealisationFiles {
  fs::path dir;
  std::string state, checkpoint;
  Provenance prov;
};

RealisationFiles files_of(const RealisationContext& cx, std::int64_t k) {
  const Experiment& e = cx.e;
  RealisationFiles f;
  f.dir = realisation_dir(cx.o.out, k);
  f.state = (f.dir / "state.h5").string();
  f.checkpoint = (f.dir / "checkpoint.h5").string();
  f.prov.experiment = e.source;
  f.prov.seed = realisation_seed(e.seed, k);
  f.prov.realisation = k;
  f.prov.threads = e.model.threads;
  f.prov.code_version = code_version();
  return f;
}

RealisationOutcome failed(const RealisationContext& cx, std::int64_t k, std::string message,
                          double wall = 0) {
  RealisationOutcome out;
  out.index = k;
  out.status = Status::failed;
  out.message = std::move(message);
  cx.display.event(k, "FAILED: " + out.message, true, wall);
  return out;
}

std::string checkpoint_what(const Checkpoint& c) {
  std::ostringstream s;
  s << "step " << c.dynamic.step << ", t = " << c.dynamic.time << ", inserted "
    << c.depositor.inserted;
  return s.str();
}

// Throws where checkpoint c is not realisation k's of this experiment, or would not continue
// bitwise with this run's threads per realisation, or names a stage the experiment lacks.
void check_checkpoint(const Checkpoint& c, const RealisationFiles& f, const Experiment& e,
                      std::int64_t k) {
  const std::string& path = f.checkpoint;
  if (c.provenance.experiment != e.source)
    throw io::h5::Error(path + ": written for a different experiment (first difference at " +
                        io::json_difference(c.provenance.experiment, e.source) + ")");
  if (c.provenance.realisation != k || c.provenance.seed != f.prov.seed)
    throw io::h5::Error(path + ": holds realisation " + std::to_string(c.provenance.realisation) +
                        ", not " + std::to_string(k));
  if (c.provenance.threads != e.model.threads)
    throw io::h5::Error(path + ": written with " + std::to_string(c.provenance.threads) +
                        " threads per realisation; resuming with " +
                        std::to_string(e.model.threads) +
                        " would not continue bitwise (pass --threads-per-realisation " +
                        std::to_string(c.provenance.threads) + ")");
}

// Where the run starts: the realisation's checkpoint where it has a sound one, else scratch.
struct Start {
  std::optional<RealisationRunner> runner;
  double wall_before = 0;  // wall seconds of the runs before this one
  std::string how = "started from scratch";
  bool resumed = false;
  std::string refusal;  // not empty: the realisation cannot go on, and this is why
};

Start resume_or_start(const RealisationContext& cx, std::int64_t k, const RealisationFiles& f) {
  const Experiment& e = cx.e;
  Start s;
  if (!fs::exists(f.checkpoint)) {
    s.runner.emplace(e, k);
    return s;
  }
  try {
    Checkpoint c = read_checkpoint(f.checkpoint);
    check_checkpoint(c, f, e, k);
    // continued under the other static criterion only from a time limit (--stop-energy)
    const std::string refusal = static_energy_change_refusal(e, c.progress, c.dynamic.time);
    if (!refusal.empty()) {
      s.refusal = "cannot continue under the " +
                  std::string(static_energy_name(e.static_translational_only)) +
                  " kinetic energy test: " + refusal + "; the checkpoint is left as it is";
      return s;
    }
    // a damaged protocol state must not index past the experiment's stages
    if (c.progress.stage < 0 || c.progress.stage > static_cast<int>(e.lifts.size()) ||
        (c.progress.lifting && c.progress.stage < 1))
      throw io::h5::Error(f.checkpoint + ": /progress: stage " + std::to_string(c.progress.stage) +
                          " does not exist in the experiment");
    core::Simulation sim(e.model, std::move(c.particles), c.dynamic);
    core::Depositor dep(e.deposition, f.prov.seed);
    dep.restore(c.depositor.inserted, c.depositor.fills, c.depositor.next_id, c.depositor.last_time,
                c.depositor.rng);
    s.how = "resumed from checkpoint (" + checkpoint_what(c) + ")";
    s.wall_before = c.wall_seconds;
    s.resumed = true;
    s.runner.emplace(e, k, std::move(sim), std::move(dep), std::move(c.progress));
  } catch (const std::exception& err) {
    if (!cx.o.restart_corrupt) {
      s.refusal = std::string("cannot resume: ") + err.what() +
                  "; the checkpoint is left as it is (rerun with --restart-corrupt to set it "
                  "aside and start this realisation again from scratch)";
      return s;
    }
    const std::string aside = f.checkpoint + ".corrupt";
    std::error_code ec;
    fs::rename(f.checkpoint, aside, ec);
    s.how = std::string("started from scratch (unreadable checkpoint moved to ") + aside + ": " +
            err.what() + ")";
    s.runner.emplace(e, k);
  }
  return s;
}

// Snapshot times not yet passed at time t (one file per requested time, index from 0).
struct SnapshotClock {
  const Experiment& e;
  std::int64_t next = 0;
  double target(std::int64_t i) const {
    return e.snapshot_every > 0 ? static_cast<double>(i + 1) * e.snapshot_every
                                : e.snapshot_times[static_cast<std::size_t>(i)];
  }
  bool enabled() const { return e.snapshot_every > 0 || !e.snapshot_times.empty(); }
  bool has(std::int64_t i) const {
    return e.snapshot_every > 0 || i < static_cast<std::int64_t>(e.snapshot_times.size());
  }
  // due at a check point within half a step of the target (the clock accumulates dt)
  bool due(std::int64_t i, double t) const { return has(i) && t + 0.5 * e.model.dt >= target(i); }
};

// What the run does at each of its check points (RealisationRunner::run): the snapshots
// due, the checkpoints (by simulated time, by wall time, and at a stop) and the display.
class CheckPoints {
 public:
  CheckPoints(const RealisationContext& cx, std::int64_t k, const RealisationFiles& f,
              const Start& start, double t_start)
      : cx_(cx), k_(k), f_(f), wall_before_(start.wall_before), snaps_{cx.e} {
    if (snaps_.enabled() && start.resumed)
      while (snaps_.has(snaps_.next) && snaps_.target(snaps_.next) <= t_start + 0.5 * cx.e.model.dt)
        ++snaps_.next;
    last_ckpt_time_ = t_start;
    first_check_ = start.resumed;  // that check point is the checkpoint itself
  }

  bool operator()(const RealisationRunner& r) {
    const double t = r.simulation().time();
    const bool stop = cx_.o.stop && cx_.o.stop->load();
    if (first_check_) {
      first_check_ = false;
      if (stop) stopped_ = true;
      cx_.display.update(k_, r.status_line());
      return !stop;
    }
    while (snaps_.due(snaps_.next, t)) write_snapshot(r);
    const double dt = cx_.e.model.dt;
    const bool by_time =
        cx_.o.checkpoint_every > 0 && t - last_ckpt_time_ >= cx_.o.checkpoint_every - 0.5 * dt;
    const bool by_wall =
        cx_.o.checkpoint_wall > 0 && seconds_since(last_ckpt_wall_) >= cx_.o.checkpoint_wall;
    if (by_time || by_wall || stop) {
      write_checkpoint(f_.checkpoint, make_checkpoint(r, f_.prov, wall_seconds()));
      last_ckpt_time_ = t;
      last_ckpt_wall_ = Clock::now();
    }
    if (stop) stopped_ = true;
    if (stop || seconds_since(last_display_) >= 0.2) {  // status_line() formats: not every check
      cx_.display.update(k_, r.status_line());
      last_display_ = Clock::now();
    }
    return !stop;
  }

  bool stopped() const { return stopped_; }
  Clock::time_point started() const { return t0_; }
  // the realisation's wall time, the runs before this one included
  double wall_seconds() const { return wall_before_ + seconds_since(t0_); }

 private:
  void write_snapshot(const RealisationRunner& r) {
    // on a copy: recording contacts may rebuild the neighbour list, which would change
    // the run's particle order
    core::Simulation copy = r.simulation();
    copy.evaluate_contacts();
    ParticleState s = capture_state(copy, cx_.e.planar);
    s.kind = "snapshot";
    s.provenance = f_.prov;
    s.message = "snapshot " + std::to_string(snaps_.next) +
                ", requested at t = " + std::to_string(snaps_.target(snaps_.next)) + ": " +
                r.status_line();
    char name[64];
    std::snprintf(name, sizeof name, "snapshot_%04lld.h5", static_cast<long long>(snaps_.next));
    write_state((f_.dir / name).string(), s);
    ++snaps_.next;
  }

  const RealisationContext& cx_;
  std::int64_t k_;
  const RealisationFiles& f_;
  double wall_before_;
  SnapshotClock snaps_;
  const Clock::time_point t0_ = Clock::now();
  double last_ckpt_time_ = 0;
  Clock::time_point last_ckpt_wall_ = t0_;
  bool first_check_ = false;
  bool stopped_ = false;
  Clock::time_point last_display_{};
};

// The run's record of a finished realisation, with the measures of `forceline deposit`
// (NaN where the packing is too shallow for the probe).
void fill_record(RunRecord& q, const RealisationResult& res, const PackingReport& m,
                 const RealisationRunner& runner, double wall_seconds) {
  q.inserted = res.inserted;
  q.removed = res.removed;
  q.retained = res.retained;
  q.steps = res.steps;
  q.wall_seconds = wall_seconds;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  q.packing_fraction = m.solid_fraction;
  q.angle_of_repose = m.has_angle ? m.angle_of_repose : nan;
  q.coordination = m.coordination.mean;
  q.coordination_no_rattlers = m.coordination.mean_no_rattlers;
  q.rattler_fraction = m.coordination.rattler_fraction;
  q.contacts = static_cast<std::int64_t>(m.coordination.contacts);
  q.phase_timers = runner.simulation().timers().table();
  q.static_energy = runner.progress().static_energy;
  q.static_energy_since = runner.progress().static_energy_since;
}

// The state file of a finished realisation (and its XDMF); its checkpoint removed, but for
// one stopped by the time limit.
RealisationOutcome write_final_state(const RealisationContext& cx, std::int64_t k,
                                     const RealisationFiles& f, RealisationRunner& runner,
                                     const RealisationResult& res, const CheckPoints& points) {
  const Experiment& e = cx.e;
  core::Simulation& sim = runner.simulation();
  // Stopped by the time limit: the checkpoint of this check point is kept, taken before the
  // measures below record the contact network (which may rebuild the neighbour list and so
  // reorder the particles), so that a later limit (--max-time) continues the run bitwise.
  const bool keep_checkpoint = runner.progress().time_limited;
  if (keep_checkpoint)
    write_checkpoint(f.checkpoint, make_checkpoint(runner, f.prov, points.wall_seconds()));
  const PackingReport m = measure_packing(e, sim);  // records the contact network too
  ParticleState s = capture_state(sim, e.planar);
  s.provenance = f.prov;
  s.is_static = res.is_static;
  s.message = res.message;
  if (keep_checkpoint) s.message += "; its checkpoint is kept: rerun with --max-time T to go on";
  fill_record(s.record, res, m, runner, points.wall_seconds());
  write_state(f.state, s);
  write_xdmf((f.dir / "state.xdmf").string(), f.state, s);
  std::error_code ec;
  if (!keep_checkpoint) fs::remove(f.checkpoint, ec);  // the state is safe: no longer needed
  RealisationOutcome out;
  out.index = k;
  out.status = res.is_static ? Status::done : Status::not_static;
  out.message = res.message;
  char line[256];
  std::snprintf(line, sizeof line, "%s: %lld grains, %lld steps, t = %.2f, %.1f s wall",
                res.is_static ? "static" : "NOT static", static_cast<long long>(res.retained),
                static_cast<long long>(res.steps), res.time, s.record.wall_seconds);
  cx.display.event(k, line, true, seconds_since(points.started()));
  return out;
}

}  // namespace

RealisationOutcome run_realisation(const RealisationContext& cx, std::int64_t k) {
  const RealisationFiles f = files_of(cx, k);
  fs::create_directories(f.dir);
  // one process per realisation (shards may share DIR): the lock dies with its process
  const FileLock lock((f.dir / ".lock").string(), false);
  if (!lock.held()) return failed(cx, k, f.dir.string() + " is being run by another process");
  remove_temporaries(f.dir, false);  // this process holds the folder's lock

  Start start = resume_or_start(cx, k, f);
  if (!start.refusal.empty()) return failed(cx, k, start.refusal);
  RealisationRunner& runner = *start.runner;
  CheckPoints points(cx, k, f, start, runner.simulation().time());
  cx.display.event(k, start.how);

  RealisationResult res;
  try {
    res = runner.run(std::ref(points));
  } catch (const std::exception& err) {
    return failed(cx, k,
                  std::string("run failed: ") + err.what() +
                      (fs::exists(f.checkpoint) ? " (the last checkpoint is kept)" : ""),
                  seconds_since(points.started()));
  }
  if (points.stopped() || !runner.progress().finished) {
    RealisationOutcome out;
    out.index = k;
    out.status = Status::interrupted;
    out.message = "interrupted at t = " + std::to_string(runner.simulation().time()) +
                  "; checkpoint written, rerun to continue";
    cx.display.event(k, out.message, true, 0);
    return out;
  }
  return write_final_state(cx, k, f, runner, res, points);
}

}  // namespace forceline::ensemble
