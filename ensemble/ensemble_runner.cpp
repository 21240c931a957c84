#include "ensemble/ensemble_runner.hpp"

#include <fcntl.h>
#include <omp.h>
#include <signal.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include "ensemble/checkpoint_file.hpp"
#include "ensemble/json_reader.hpp"
#include "ensemble/measures.hpp"
#include "ensemble/state_file.hpp"

namespace forceline::ensemble {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string hms(double s) {
  if (!std::isfinite(s) || s < 0) return "--";
  const long v = std::lround(s);
  char b[32];
  if (v >= 3600)
    std::snprintf(b, sizeof b, "%ldh%02ldm", v / 3600, (v / 60) % 60);
  else if (v >= 60)
    std::snprintf(b, sizeof b, "%ldm%02lds", v / 60, v % 60);
  else
    std::snprintf(b, sizeof b, "%lds", v);
  return b;
}

// ---- progress display --------------------------------------------------------------------

// One line per running realisation under a header (terminal, redrawn in place), or log
// lines: a line at every start and end and one per realisation every `log_interval` s.
class Display {
 public:
  Display(std::FILE* f, bool tty, double log_interval, std::string name, std::size_t todo,
          std::size_t skipped, int concurrent)
      : f_(f),
        tty_(tty),
        log_interval_(log_interval),
        name_(std::move(name)),
        todo_(todo),
        skipped_(skipped),
        concurrent_(concurrent) {}

  void event(std::int64_t k, const std::string& text, bool ended = false, double wall = 0) {
    std::lock_guard<std::mutex> g(m_);
    if (ended) {
      running_.erase(k);
      ++ended_;
      wall_sum_ += wall;
    }
    emit("realisation " + std::to_string(k) + ": " + text);
    draw(true);
  }

  // a line about the whole ensemble
  void note(const std::string& text) {
    std::lock_guard<std::mutex> g(m_);
    emit(text);
  }

  void update(std::int64_t k, const std::string& line) {
    std::lock_guard<std::mutex> g(m_);
    auto& r = running_[k];
    r.line = line;
    const auto now = Clock::now();
    if (tty_) {
      draw(false);
    } else if (r.last_log == Clock::time_point{} ||
               std::chrono::duration<double>(now - r.last_log).count() >= log_interval_) {
      r.last_log = now;
      log(line + " | " + header());
    }
  }

  void finish() {
    std::lock_guard<std::mutex> g(m_);
    if (tty_) erase();
  }

 private:
  struct Running {
    std::string line;
    Clock::time_point last_log{};
  };

  std::string header() const {
    std::ostringstream s;
    const double eta = ended_ > 0 ? wall_sum_ / static_cast<double>(ended_) *
                                        static_cast<double>(todo_ - ended_) / concurrent_
                                  : std::numeric_limits<double>::quiet_NaN();
    s << name_ << ": " << ended_ << "/" << todo_ << " ended";
    if (skipped_) s << " (+" << skipped_ << " done earlier)";
    s << ", " << running_.size() << " running, ETA " << hms(eta);
    return s.str();
  }
  void log(const std::string& s) {
    const auto t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
    char ts[32];
    std::strftime(ts, sizeof ts, "%H:%M:%S", std::localtime(&t));
    std::fprintf(f_, "[%s] %s\n", ts, s.c_str());
    std::fflush(f_);
  }
  void emit(const std::string& s) {
    if (tty_) {
      erase();
      std::fprintf(f_, "%s\n", s.c_str());
    } else {
      log(s);
    }
  }
  void erase() {
    if (drawn_ > 0) std::fprintf(f_, "\033[%dA\r\033[J", drawn_);
    drawn_ = 0;
  }
  void draw(bool force) {
    if (!tty_) return;
    const auto now = Clock::now();
    if (!force && std::chrono::duration<double>(now - last_draw_).count() < 0.25) return;
    last_draw_ = now;
    erase();
    std::fprintf(f_, "%s\n", header().c_str());
    for (const auto& [k, r] : running_) std::fprintf(f_, "  %s\n", r.line.c_str());
    drawn_ = 1 + static_cast<int>(running_.size());
    std::fflush(f_);
  }

  std::mutex m_;
  std::FILE* f_;
  bool tty_;
  double log_interval_;
  std::string name_;
  std::size_t todo_, skipped_;
  int concurrent_;
  std::size_t ended_ = 0;
  double wall_sum_ = 0;
  std::map<std::int64_t, Running> running_;
  int drawn_ = 0;
  Clock::time_point last_draw_{};
};

// ---- one realisation ---------------------------------------------------------------------

struct Context {
  const Experiment& e;  // with model.threads = threads per realisation
  const EnsembleOptions& o;
  Display& display;
};

std::string checkpoint_what(const Checkpoint& c) {
  std::ostringstream s;
  s << "step " << c.dynamic.step << ", t = " << c.dynamic.time << ", inserted "
    << c.depositor.inserted;
  return s.str();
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

// A temporary file of a write (".NAME.tmp.PID.N", write_atomically) by its name.
bool is_temporary(const std::string& name) {
  return name.size() > 1 && name[0] == '.' && name.find(".tmp.") != std::string::npos;
}

// Removes the temporary files of writes cut short by a kill. In a folder other processes
// may be writing to (DIR itself, shared by shards), only those whose writer is gone:
// removing a live writer's temporary would fail its rename.
void remove_temporaries(const fs::path& dir, bool only_dead_writers) {
  std::error_code ec;
  for (const auto& f : fs::directory_iterator(dir, ec)) {
    const std::string name = f.path().filename().string();
    if (!is_temporary(name)) continue;
    const auto at = name.find(".tmp.");
    if (only_dead_writers) {
      const long pid = std::atol(name.c_str() + at + 5);
      if (pid <= 0 || pid == static_cast<long>(::getpid()) ||
          !(::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH))
        continue;
    }
    fs::remove(f.path(), ec);
  }
}

// An exclusive flock on a lock file for the lifetime of the object: DIR/realisation_K/.lock
// (tried five times over 80 ms: `forceline status` probes it for microseconds; held longer,
// another process runs it) or DIR/.ensemble.lock (waited for: the folder's metadata is read
// and rewritten under it). The lock dies with its process.
class FileLock {
 public:
  FileLock(const std::string& path, bool wait)
      : fd_(::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644)) {
    if (fd_ < 0) return;
    if (wait) {
      held_ = ::flock(fd_, LOCK_EX) == 0;
      return;
    }
    for (int attempt = 0; attempt < 5 && !held_; ++attempt) {
      if (attempt > 0) std::this_thread::sleep_for(std::chrono::milliseconds(20));
      held_ = ::flock(fd_, LOCK_EX | LOCK_NB) == 0;
    }
  }
  ~FileLock() {
    if (fd_ >= 0) ::close(fd_);
  }
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;
  bool held() const { return held_; }

 private:
  int fd_;
  bool held_ = false;
};

// Writes `path` unless it exists, exclusively: a complete temporary file is hard-linked into
// place, which fails when another process got there first (atomic also on NFS, where
// O_EXCL is not). Where the file system has no hard links it falls back to a rename.
void create_text_exclusively(const fs::path& path, const std::string& text) {
  const fs::path tmp =
      path.parent_path() / ("." + path.filename().string() + ".new." + std::to_string(::getpid()));
  write_text_atomically(tmp.string(), text);
  if (::link(tmp.c_str(), path.c_str()) != 0 && errno != EEXIST && !fs::exists(path)) {
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) throw std::runtime_error(path.string() + ": cannot create: " + ec.message());
  }
  std::error_code ec;
  fs::remove(tmp, ec);
}

bool has_temporaries(const fs::path& dir) {
  std::error_code ec;
  for (const auto& f : fs::directory_iterator(dir, ec))
    if (is_temporary(f.path().filename().string())) return true;
  return false;
}

// A finished realisation's folder as a kill may have left it: between the state's rename
// and the removal of the checkpoint it replaces (static states keep none), before the
// state's XDMF was written, or inside that write (its temporary). All are finished here,
// under the realisation's lock (skipped if another process holds it: that one is finishing
// the folder itself).
void tidy_finished(const fs::path& dir, const std::string& state_path, const ParticleState& s) {
  const fs::path ckpt = dir / "checkpoint.h5", xdmf = dir / "state.xdmf";
  const bool stale_checkpoint = s.is_static && fs::exists(ckpt);
  if (!stale_checkpoint && fs::exists(xdmf) && !has_temporaries(dir)) return;
  const FileLock lock((dir / ".lock").string(), false);
  if (!lock.held()) return;
  remove_temporaries(dir, false);  // this process holds the folder's lock
  std::error_code ec;
  if (stale_checkpoint) fs::remove(ckpt, ec);
  if (!fs::exists(xdmf)) write_xdmf(xdmf.string(), state_path, s);
}

RealisationOutcome run_one(const Context& cx, std::int64_t k) {
  using Status = RealisationOutcome::Status;
  const Experiment& e = cx.e;
  RealisationOutcome out;
  out.index = k;
  const fs::path dir = realisation_dir(cx.o.out, k);
  const std::string state_path = (dir / "state.h5").string();
  const std::string ckpt_path = (dir / "checkpoint.h5").string();
  Provenance prov;
  prov.experiment = e.source;
  prov.seed = realisation_seed(e.seed, k);
  prov.realisation = k;
  prov.threads = e.model.threads;
  prov.code_version = code_version();
  fs::create_directories(dir);
  // one process per realisation (shards may share DIR): the lock dies with its process
  const FileLock lock((dir / ".lock").string(), false);
  if (!lock.held()) {
    out.status = Status::failed;
    out.message = dir.string() + " is being run by another process";
    cx.display.event(k, "FAILED: " + out.message, true);
    return out;
  }
  remove_temporaries(dir, false);  // this process holds the folder's lock

  std::optional<RealisationRunner> runner;
  double wall_before = 0;
  std::string how = "started from scratch";
  bool resumed = false;
  if (fs::exists(ckpt_path)) {
    try {
      Checkpoint c = read_checkpoint(ckpt_path);
      if (c.provenance.experiment != e.source)
        throw h5::Error(ckpt_path + ": written for a different experiment (first difference at " +
                        json_difference(c.provenance.experiment, e.source) + ")");
      if (c.provenance.realisation != k || c.provenance.seed != prov.seed)
        throw h5::Error(ckpt_path + ": holds realisation " +
                        std::to_string(c.provenance.realisation) + ", not " + std::to_string(k));
      if (c.provenance.threads != e.model.threads)
        throw h5::Error(ckpt_path + ": written with " + std::to_string(c.provenance.threads) +
                        " threads per realisation; resuming with " +
                        std::to_string(e.model.threads) +
                        " would not continue bitwise (pass --threads-per-realisation " +
                        std::to_string(c.provenance.threads) + ")");
      // continued under the other static criterion only from a time limit (--stop-energy)
      const std::string refusal = static_energy_change_refusal(e, c.progress, c.dynamic.time);
      if (!refusal.empty()) {
        out.status = Status::failed;
        out.message = "cannot continue under the " +
                      std::string(static_energy_name(e.static_translational_only)) +
                      " kinetic energy test: " + refusal + "; the checkpoint is left as it is";
        cx.display.event(k, "FAILED: " + out.message, true);
        return out;
      }
      // a damaged protocol state must not index past the experiment's stages
      if (c.progress.stage < 0 || c.progress.stage > static_cast<int>(e.lifts.size()) ||
          (c.progress.lifting && c.progress.stage < 1))
        throw h5::Error(ckpt_path + ": /progress: stage " + std::to_string(c.progress.stage) +
                        " does not exist in the experiment");
      core::Simulation sim(e.model, std::move(c.particles), c.dynamic);
      core::Depositor dep(e.deposition, prov.seed);
      dep.restore(c.depositor.inserted, c.depositor.fills, c.depositor.next_id,
                  c.depositor.last_time, c.depositor.rng);
      how = "resumed from checkpoint (" + checkpoint_what(c) + ")";
      wall_before = c.wall_seconds;
      resumed = true;
      runner.emplace(e, k, std::move(sim), std::move(dep), std::move(c.progress));
    } catch (const std::exception& err) {
      if (!cx.o.restart_corrupt) {
        out.status = Status::failed;
        out.message = std::string("cannot resume: ") + err.what() +
                      "; the checkpoint is left as it is (rerun with --restart-corrupt to set it "
                      "aside and start this realisation again from scratch)";
        cx.display.event(k, "FAILED: " + out.message, true);
        return out;
      }
      const std::string aside = ckpt_path + ".corrupt";
      std::error_code ec;
      fs::rename(ckpt_path, aside, ec);
      how = std::string("started from scratch (unreadable checkpoint moved to ") + aside + ": " +
            err.what() + ")";
    }
  }
  if (!runner) runner.emplace(e, k);

  const auto t0 = Clock::now();
  cx.display.event(k, how);
  SnapshotClock snaps{e};
  const double t_start = runner->simulation().time();
  if (snaps.enabled() && resumed)
    while (snaps.has(snaps.next) && snaps.target(snaps.next) <= t_start + 0.5 * e.model.dt)
      ++snaps.next;
  double last_ckpt_time = t_start;
  auto last_ckpt_wall = t0;
  bool first_check = resumed;  // that check point is the checkpoint itself
  bool stopped = false;
  auto last_display = Clock::time_point{};

  auto on_check = [&](const RealisationRunner& r) {
    const core::Simulation& sim = r.simulation();
    const double t = sim.time();
    const bool stop = cx.o.stop && cx.o.stop->load();
    if (first_check) {
      first_check = false;
      if (stop) stopped = true;
      cx.display.update(k, r.status_line());
      return !stop;
    }
    while (snaps.due(snaps.next, t)) {
      // on a copy: recording contacts may rebuild the neighbour list, which would change
      // the run's particle order
      core::Simulation copy = sim;
      copy.evaluate_contacts();
      ParticleState s = capture_state(copy, e.planar);
      s.kind = "snapshot";
      s.provenance = prov;
      s.message = "snapshot " + std::to_string(snaps.next) +
                  ", requested at t = " + std::to_string(snaps.target(snaps.next)) + ": " +
                  r.status_line();
      char name[64];
      std::snprintf(name, sizeof name, "snapshot_%04lld.h5", static_cast<long long>(snaps.next));
      write_state((dir / name).string(), s);
      ++snaps.next;
    }
    const bool by_time =
        cx.o.checkpoint_every > 0 && t - last_ckpt_time >= cx.o.checkpoint_every - 0.5 * e.model.dt;
    const bool by_wall =
        cx.o.checkpoint_wall > 0 && seconds_since(last_ckpt_wall) >= cx.o.checkpoint_wall;
    if (by_time || by_wall || stop) {
      write_checkpoint(ckpt_path, make_checkpoint(r, prov, wall_before + seconds_since(t0)));
      last_ckpt_time = t;
      last_ckpt_wall = Clock::now();
    }
    if (stop) stopped = true;
    if (stop || seconds_since(last_display) >= 0.2) {  // status_line() formats: not every check
      cx.display.update(k, r.status_line());
      last_display = Clock::now();
    }
    return !stop;
  };

  RealisationResult res;
  try {
    res = runner->run(on_check);
  } catch (const std::exception& err) {
    out.status = Status::failed;
    out.message = std::string("run failed: ") + err.what() +
                  (fs::exists(ckpt_path) ? " (the last checkpoint is kept)" : "");
    cx.display.event(k, "FAILED: " + out.message, true, seconds_since(t0));
    return out;
  }
  if (stopped || !runner->progress().finished) {
    out.status = Status::interrupted;
    out.message = "interrupted at t = " + std::to_string(runner->simulation().time()) +
                  "; checkpoint written, rerun to continue";
    cx.display.event(k, out.message, true, 0);
    return out;
  }

  core::Simulation& sim = runner->simulation();
  // Stopped by the time limit: the checkpoint of this check point is kept, taken before the
  // measures below record the contact network (which may rebuild the neighbour list and so
  // reorder the particles), so that a later limit (--max-time) continues the run bitwise.
  const bool keep_checkpoint = runner->progress().time_limited;
  if (keep_checkpoint)
    write_checkpoint(ckpt_path, make_checkpoint(*runner, prov, wall_before + seconds_since(t0)));
  const PackingReport m = measure_packing(e, sim);  // records the contact network too
  ParticleState s = capture_state(sim, e.planar);
  s.provenance = prov;
  s.is_static = res.is_static;
  s.message = res.message;
  if (keep_checkpoint) s.message += "; its checkpoint is kept: rerun with --max-time T to go on";
  RunRecord& q = s.record;
  q.inserted = res.inserted;
  q.removed = res.removed;
  q.retained = res.retained;
  q.steps = res.steps;
  q.wall_seconds = wall_before + seconds_since(t0);
  // the measures of `forceline deposit`; NaN where the packing is too shallow for the probe
  const double nan = std::numeric_limits<double>::quiet_NaN();
  q.packing_fraction = m.solid_fraction;
  q.angle_of_repose = m.has_angle ? m.angle_of_repose : nan;
  q.coordination = m.coordination.mean;
  q.coordination_no_rattlers = m.coordination.mean_no_rattlers;
  q.rattler_fraction = m.coordination.rattler_fraction;
  q.contacts = static_cast<std::int64_t>(m.coordination.contacts);
  q.phase_timers = sim.timers().table();
  q.static_energy = runner->progress().static_energy;
  q.static_energy_since = runner->progress().static_energy_since;
  write_state(state_path, s);
  write_xdmf((dir / "state.xdmf").string(), state_path, s);
  std::error_code ec;
  if (!keep_checkpoint) fs::remove(ckpt_path, ec);  // the state is safe: no longer needed
  out.status = res.is_static ? Status::done : Status::not_static;
  out.message = res.message;
  char line[256];
  std::snprintf(line, sizeof line, "%s: %lld grains, %lld steps, t = %.2f, %.1f s wall",
                res.is_static ? "static" : "NOT static", static_cast<long long>(res.retained),
                static_cast<long long>(res.steps), res.time, q.wall_seconds);
  cx.display.event(k, line, true, seconds_since(t0));
  return out;
}

const char* status_name(RealisationOutcome::Status s) {
  switch (s) {
    case RealisationOutcome::Status::done:
      return "static";
    case RealisationOutcome::Status::skipped:
      return "done earlier";
    case RealisationOutcome::Status::failed:
      return "failed";
    case RealisationOutcome::Status::interrupted:
      return "interrupted";
    case RealisationOutcome::Status::not_static:
      return "not static";
  }
  return "?";
}

// The summary is built from the state files on disk, so it covers realisations finished by
// earlier runs as well.
}  // namespace

nlohmann::json ensemble_summary(const Experiment& e, const std::string& dir, std::int64_t n,
                                int shard, int shards,
                                const std::vector<RealisationOutcome>& outcomes, double run_wall) {
  nlohmann::json rows = nlohmann::json::array();
  std::int64_t steps = 0, n_static = 0, n_finished = 0;
  double wall = 0, particles = 0, phi = 0, z = 0, znr = 0;
  std::int64_t n_phi = 0;
  nlohmann::json failed = nlohmann::json::array(), interrupted = nlohmann::json::array();
  for (const auto& oc : outcomes) {
    nlohmann::json row = {{"index", oc.index},
                          {"seed", realisation_seed(e.seed, oc.index)},
                          {"status", status_name(oc.status)}};
    const std::string path = (fs::path(realisation_dir(dir, oc.index)) / "state.h5").string();
    if (oc.status == RealisationOutcome::Status::failed) {
      row["message"] = oc.message;
      failed.push_back(oc.index);
    } else if (oc.status == RealisationOutcome::Status::interrupted) {
      interrupted.push_back(oc.index);
    } else {
      try {
        const ParticleState s = read_state_header(path);
        const RunRecord& q = s.record;
        auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
        row.update({{"is_static", s.is_static},
                    {"message", s.message},
                    {"state", fs::relative(path, dir).string()},
                    {"steps", q.steps},
                    {"time", s.time},
                    {"wall_seconds", q.wall_seconds},
                    {"particles", q.retained},
                    {"inserted", q.inserted},
                    {"removed", q.removed},
                    {"contacts", q.contacts},
                    {"packing_fraction", num(q.packing_fraction)},
                    {"angle_of_repose", num(q.angle_of_repose)},
                    {"coordination", q.coordination},
                    {"coordination_no_rattlers", q.coordination_no_rattlers},
                    {"rattler_fraction", q.rattler_fraction}});
        ++n_finished;
        n_static += s.is_static;
        steps += q.steps;
        wall += q.wall_seconds;
        particles += static_cast<double>(q.retained);
        z += q.coordination;
        znr += q.coordination_no_rattlers;
        if (std::isfinite(q.packing_fraction)) {
          phi += q.packing_fraction;
          ++n_phi;
        }
      } catch (const std::exception& err) {
        row["status"] = "failed";
        row["message"] = err.what();
        failed.push_back(oc.index);
      }
    }
    rows.push_back(std::move(row));
  }
  auto mean = [&](double s, std::int64_t c) {
    return c > 0 ? nlohmann::json(s / static_cast<double>(c)) : nlohmann::json();
  };
  return {
      {"experiment", e.name},
      {"experiment_file", "experiment.json"},
      {"code_version", code_version()},
      {"realisations", n},
      {"shard", {shard, shards}},
      {"threads_per_realisation", e.model.threads},
      {"finished", n_finished},
      {"static", n_static},
      {"not_static", n_finished - n_static},
      {"failed", failed},
      {"interrupted", interrupted},
      {"steps", steps},
      {"realisation_wall_seconds", wall},
      {"run_wall_seconds", run_wall},
      {"mean",
       {{"particles", mean(particles, n_finished)},
        {"packing_fraction", mean(phi, n_phi)},
        {"coordination", mean(z, n_finished)},
        {"coordination_no_rattlers", mean(znr, n_finished)}}},
      {"coordination_definition",
       "2 * contacts / particles over mobile particles (contacts with frozen grains and walls "
       "count once, for the mobile grain); rattlers: mobile grains with fewer than 2 contacts"},
      {"packing_fraction_definition",
       "solid fraction (2-D: area fraction) of the grains with centres within 0.3 R of the axis "
       "(of the mid-plane, over the period, where a 3-D box is periodic in y), from 2 d_p "
       "above the base to 2 d_p below the free surface there (1 d_p margins where the surface "
       "there is less than 7 d_p high; not measured where the band is under 1.5 d_p)"},
      {"per_realisation", rows}};
}

std::vector<RealisationOutcome> outcomes_on_disk(const std::string& dir, std::int64_t n,
                                                 const std::map<std::int64_t, std::string>& failures,
                                                 const std::string& missing) {
  std::vector<RealisationOutcome> outcomes;
  for (std::int64_t k = 0; k < n; ++k) {
    RealisationOutcome oc;
    oc.index = k;
    const std::string state = (fs::path(realisation_dir(dir, k)) / "state.h5").string();
    if (fs::exists(state)) {
      const ParticleState h = read_state_header(state);
      oc.status =
          h.is_static ? RealisationOutcome::Status::done : RealisationOutcome::Status::not_static;
      oc.message = h.message;
    } else {
      const auto f = failures.find(k);
      oc.status = f != failures.end() ? RealisationOutcome::Status::failed
                                      : RealisationOutcome::Status::interrupted;
      oc.message = f != failures.end() ? f->second : missing;
    }
    outcomes.push_back(std::move(oc));
  }
  return outcomes;
}

EnsembleReport summarise_ensemble(const EnsembleOptions& o) {
  const PreparedEnsemble prepared = prepare_ensemble(o);
  EnsembleReport rep;
  rep.outcomes = outcomes_on_disk(o.out, prepared.realisations, {}, "not finished");
  for (auto& oc : rep.outcomes) {
    // as run_ensemble: a state of another experiment or realisation is reported, not used
    if (oc.status == RealisationOutcome::Status::done ||
        oc.status == RealisationOutcome::Status::not_static) {
      const std::string path = (fs::path(realisation_dir(o.out, oc.index)) / "state.h5").string();
      const Provenance p = read_state_header(path).provenance;
      if (p.experiment != prepared.experiment.source || p.realisation != oc.index) {
        oc.status = RealisationOutcome::Status::failed;
        oc.message = path + ": belongs to another experiment or realisation; left untouched";
      }
    }
    rep.failed += oc.status == RealisationOutcome::Status::failed;
    rep.done += oc.status == RealisationOutcome::Status::done;
    rep.not_static += oc.status == RealisationOutcome::Status::not_static;
    rep.interrupted += oc.status == RealisationOutcome::Status::interrupted;
  }
  rep.summary_path = (fs::path(o.out) / "summary.json").string();
  nlohmann::json s =
      ensemble_summary(prepared.experiment, o.out, prepared.realisations, 1, 1, rep.outcomes, 0);
  s["shard"] = nullptr;
  s["run_wall_seconds_definition"] = "nothing run: summarised from the states on disk";
  write_text_atomically(rep.summary_path, s.dump(1) + "\n");
  return rep;
}

std::vector<std::int64_t> shard_realisations(std::int64_t n, int shard, int shards) {
  if (shards < 1 || shard < 1 || shard > shards)
    throw std::invalid_argument("shard " + std::to_string(shard) + "/" + std::to_string(shards) +
                                ": expected K/N with 1 <= K <= N");
  std::vector<std::int64_t> ks;
  for (std::int64_t k = shard - 1; k < n; k += shards) ks.push_back(k);
  return ks;
}

std::string realisation_dir(const std::string& out, std::int64_t k) {
  char name[40];
  std::snprintf(name, sizeof name, "realisation_%05lld", static_cast<long long>(k));
  return (fs::path(out) / name).string();
}

std::int64_t realisation_index(const std::string& name) {
  const std::string prefix = "realisation_";
  if (name.rfind(prefix, 0) != 0 || name.size() == prefix.size() ||
      name.size() > prefix.size() + 15)
    return -1;
  const std::string digits = name.substr(prefix.size());
  if (!std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return -1;
  return std::stoll(digits);
}

void adopt_experiment_copy(const std::string& dir, const Experiment& e,
                           const std::string& source) {
  const fs::path copy = fs::path(dir) / "experiment.json";
  fs::create_directories(dir);
  if (!fs::exists(copy)) create_text_exclusively(copy, e.source.dump(1) + "\n");
  const nlohmann::json held = load_json_file(copy.string());
  if (held != e.source)
    throw std::invalid_argument(dir + " holds a different experiment (" + copy.string() +
                                " differs from " + source + " at " +
                                json_difference(held, e.source) + "); use another --out folder");
}

PreparedEnsemble prepare_ensemble(const EnsembleOptions& o) {
  if (o.out.empty()) throw std::invalid_argument("missing --out DIR");
  const fs::path out(o.out);
  const fs::path copy = out / "experiment.json";
  const fs::path meta = out / "ensemble.json";
  if (o.resume && !fs::exists(copy))
    throw std::invalid_argument(o.out + ": no ensemble to resume (no experiment.json)");
  const std::string source = o.experiment.empty() ? copy.string() : o.experiment;
  if (source.empty() || (!o.resume && o.experiment.empty()))
    throw std::invalid_argument("missing EXPERIMENT.json");
  Experiment e = read_experiment(source);
  if (o.realisations == 0 || o.realisations < -1)
    throw std::invalid_argument("--realisations must be >= 1");
  if (o.max_time && !(*o.max_time > 0 && std::isfinite(*o.max_time)))
    throw std::invalid_argument("--max-time must be a positive number of time units");
  if (o.stop_energy && !is_static_energy_name(*o.stop_energy))
    throw std::invalid_argument("--stop-energy must be " + static_energy_names_text() + ", not '" +
                                *o.stop_energy + "'");

  // The folder belongs to one experiment: the first process creates experiment.json,
  // every process compares it with its experiment.
  adopt_experiment_copy(o.out, e, source);

  // ... and one thread count per realisation; N only grows. ensemble.json is read and
  // rewritten under DIR/.ensemble.lock so that concurrent shards do not undo each other.
  const FileLock lock((out / ".ensemble.lock").string(), true);
  nlohmann::json ensemble_meta = nlohmann::json::object();
  remove_temporaries(out, true);  // a kill while DIR's own files were being written
  if (fs::exists(meta)) ensemble_meta = load_json_file(meta.string());
  int threads_per = o.threads_per_realisation > 0 ? o.threads_per_realisation : e.model.threads;
  if (o.threads_per_realisation <= 0 && ensemble_meta.contains("threads_per_realisation"))
    threads_per = ensemble_meta["threads_per_realisation"].get<int>();
  if (ensemble_meta.contains("threads_per_realisation") &&
      ensemble_meta["threads_per_realisation"].get<int>() != threads_per)
    throw std::invalid_argument(
        o.out + " was run with " + ensemble_meta["threads_per_realisation"].dump() +
        " threads per realisation; results are bitwise reproducible only for a fixed count, "
        "so the ensemble must continue with --threads-per-realisation " +
        ensemble_meta["threads_per_realisation"].dump());
  e.model.threads = threads_per;
  // e.source keeps the experiment's: the same one
  if (o.max_time) e.max_time = *o.max_time;
  if (o.stop_energy) e.static_translational_only = *o.stop_energy == static_energy_name(true);
  std::int64_t n = o.realisations;
  if (n < 0) n = ensemble_meta.value("realisations", std::int64_t{1});
  if (ensemble_meta.contains("realisations"))
    n = std::max<std::int64_t>(n, ensemble_meta["realisations"].get<std::int64_t>());
  write_text_atomically(
      meta.string(),
      nlohmann::json(
          {{"realisations", n},
           {"threads_per_realisation", threads_per},
           {"seed_rule", "realisation k uses realisation_seed(seed, k) (docs/FORMATS.md)"}})
              .dump(1) +
          "\n");
  return {std::move(e), n};
}

EnsembleReport run_ensemble(const EnsembleOptions& o) {
  const auto t0 = Clock::now();
  shard_realisations(0, o.shard, o.shards);  // rejects a bad K/N before DIR is touched
  if (!(o.checkpoint_every >= 0) || !(o.checkpoint_wall >= 0))
    throw std::invalid_argument("checkpoint intervals must be >= 0");
  const fs::path out(o.out);
  PreparedEnsemble prepared = prepare_ensemble(o);
  const Experiment& e = prepared.experiment;
  const std::int64_t n = prepared.realisations;
  const int threads_per = e.model.threads;
  const auto ks = shard_realisations(n, o.shard, o.shards);

  // finished realisations (a valid state.h5) are skipped; a damaged one is reported, never
  // overwritten
  EnsembleReport rep;
  std::vector<std::int64_t> todo;
  std::vector<RealisationOutcome> outcomes(ks.size());
  for (std::size_t q = 0; q < ks.size(); ++q) {
    outcomes[q].index = ks[q];
    const std::string state = (fs::path(realisation_dir(o.out, ks[q])) / "state.h5").string();
    if (!fs::exists(state)) {
      todo.push_back(static_cast<std::int64_t>(q));
      continue;
    }
    try {
      const ParticleState s = read_state(state);
      if (s.provenance.experiment != e.source || s.provenance.realisation != ks[q])
        throw h5::Error(state + ": belongs to another experiment or realisation");
      // stopped short of a time limit raised since (--max-time), with the checkpoint it
      // kept there: it goes on (and its state is replaced when it ends)
      const bool go_on = !s.is_static && s.time < e.max_time - 0.5 * e.model.dt &&
                         fs::exists(fs::path(realisation_dir(o.out, ks[q])) / "checkpoint.h5");
      if (go_on) {
        todo.push_back(static_cast<std::int64_t>(q));
        continue;
      }
      outcomes[q].status = RealisationOutcome::Status::skipped;
      outcomes[q].message = s.message;
      try {  // not "unreadable" if this fails: the state is fine
        tidy_finished(realisation_dir(o.out, ks[q]), state, s);
      } catch (const std::exception& err) {
        outcomes[q].message += std::string("; its folder could not be tidied: ") + err.what();
      }
    } catch (const std::exception& err) {
      outcomes[q].status = RealisationOutcome::Status::failed;
      outcomes[q].message = std::string("finished state unreadable: ") + err.what() +
                            "; left untouched (move it away to rerun this realisation)";
    }
  }
  const int total = o.threads > 0 ? o.threads : omp_get_max_threads();
  const int concurrent =
      std::max(1, std::min<int>(total / std::max(1, threads_per),
                                static_cast<int>(std::max<std::size_t>(1, todo.size()))));
  const bool tty =
      o.progress_mode < 0 ? (o.progress && isatty(fileno(o.progress))) : o.progress_mode == 1;
  Display display(o.progress ? o.progress : stderr, tty, o.log_interval, e.name, todo.size(),
                  ks.size() - todo.size(), concurrent);
  if (o.realisations > 0 && n > o.realisations)
    display.note(o.out + " already holds " + std::to_string(n) + " realisations (" +
                 (out / "ensemble.json").string() + "); an ensemble never shrinks, so all " +
                 std::to_string(n) + " are run, not --realisations " +
                 std::to_string(o.realisations));
  for (const auto& oc : outcomes)
    if (oc.status == RealisationOutcome::Status::failed)
      display.event(oc.index, "FAILED: " + oc.message);
  const Context cx{e, o, display};

  // Workers take the next realisation in index order (a dynamic schedule). They are plain
  // threads, not an outer OpenMP team: each one is then an initial thread with its own
  // OpenMP pool for the realisation's P threads, where nested OpenMP teams would be
  // recreated at every parallel region of every step.
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t t; (t = next.fetch_add(1)) < todo.size();) {
      auto& oc = outcomes[static_cast<std::size_t>(todo[t])];
      if (o.stop && o.stop->load()) {
        oc.status = RealisationOutcome::Status::interrupted;
        oc.message = "not started (interrupted)";
        continue;
      }
      try {
        oc = run_one(cx, oc.index);
      } catch (const std::exception& err) {
        oc.status = RealisationOutcome::Status::failed;
        oc.message = err.what();
        display.event(oc.index, std::string("FAILED: ") + err.what(), true);
      } catch (...) {
        oc.status = RealisationOutcome::Status::failed;
        oc.message = "unknown error";
      }
    }
  };
  std::vector<std::thread> workers;
  for (int w = 1; w < concurrent; ++w) workers.emplace_back(worker);
  worker();
  for (auto& w : workers) w.join();
  display.finish();

  for (const auto& oc : outcomes) {
    switch (oc.status) {
      case RealisationOutcome::Status::done:
        ++rep.done;
        break;
      case RealisationOutcome::Status::skipped:
        ++rep.skipped;
        break;
      case RealisationOutcome::Status::failed:
        ++rep.failed;
        break;
      case RealisationOutcome::Status::interrupted:
        ++rep.interrupted;
        break;
      case RealisationOutcome::Status::not_static:
        ++rep.not_static;
        break;
    }
  }
  const std::string name = o.shards > 1 ? "summary_shard_" + std::to_string(o.shard) + "_of_" +
                                              std::to_string(o.shards) + ".json"
                                        : "summary.json";
  rep.summary_path = (out / name).string();
  write_text_atomically(
      rep.summary_path,
      ensemble_summary(e, o.out, n, o.shard, o.shards, outcomes, seconds_since(t0)).dump(1) + "\n");
  rep.outcomes = std::move(outcomes);
  return rep;
}

}  // namespace forceline::ensemble
