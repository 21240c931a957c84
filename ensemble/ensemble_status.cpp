#include "ensemble/ensemble_status.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "core/simulation.hpp"
#include "ensemble/checkpoint_file.hpp"
#include "ensemble/ensemble_runner.hpp"
#include "ensemble/experiment.hpp"
#include "ensemble/state_file.hpp"
#include "io/json_reader.hpp"

namespace forceline::ensemble {

namespace fs = std::filesystem;
using Kind = RealisationStatus::Kind;

namespace {

// Whether a process holds the realisation's lock now: a shared lock is tried without
// waiting and dropped at once (the lock file is not created where it is missing).
bool locked_by_a_process(const fs::path& lock_file) {
  const int fd = ::open(lock_file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool free = ::flock(fd, LOCK_SH | LOCK_NB) == 0;
  if (free) ::flock(fd, LOCK_UN);
  ::close(fd);
  return !free;
}

double seconds_since_written(const fs::path& p) {
  std::error_code ec;
  const auto t = fs::last_write_time(p, ec);
  if (ec) return -1;
  const auto age = fs::file_time_type::clock::now() - t;
  return std::max(0.0, std::chrono::duration<double>(age).count());
}

// Keeps a realisation's static criterion where it is not the experiment's.
void note_static_energy(const EnsembleStatus& s, const std::string& energy, double since,
                        RealisationStatus& r) {
  if (energy.empty() || energy == static_energy_name(s.translational_only)) return;
  r.static_energy = energy;
  r.static_energy_since = since;
}

RealisationStatus one(const EnsembleStatus& s, const std::string& dir, std::int64_t k) {
  RealisationStatus r;
  r.index = k;
  const fs::path rd = realisation_dir(dir, k);
  const fs::path state = rd / "state.h5", ckpt = rd / "checkpoint.h5";
  const bool running = locked_by_a_process(rd / ".lock");
  // a realisation that ended not static and is being continued (--max-time) has both
  if (fs::exists(state) && !(running && fs::exists(ckpt))) {
    try {
      const ParticleState st = read_state_header(state.string());
      r.kind = st.is_static ? Kind::static_state : Kind::not_static;
      r.time = st.time;
      r.steps = st.step;
      r.grains = st.record.retained;
      r.inserted = st.record.inserted;
      r.wall_seconds = st.record.wall_seconds;
      r.message = st.message;
      note_static_energy(s, st.record.static_energy, st.record.static_energy_since, r);
    } catch (const std::exception& e) {
      r.kind = Kind::unreadable;
      r.message = e.what();
    }
    return r;
  }
  if (!fs::exists(ckpt)) {
    r.kind = running ? Kind::running : Kind::not_started;
    return r;
  }
  r.has_checkpoint = true;
  r.checkpoint_age = seconds_since_written(ckpt);
  try {
    const Checkpoint c = read_checkpoint(ckpt.string());
    r.kind = running ? Kind::running : Kind::paused;
    r.time = c.dynamic.time;
    r.steps = c.dynamic.step;
    r.inserted = c.depositor.inserted;
    r.wall_seconds = c.wall_seconds;
    // the energy per mobile grain that the static test reads
    r.grains = static_cast<std::int64_t>(core::mobile_count(c.particles));
    // (the checkpoint's own criterion where a run changed it: --stop-energy)
    const bool translational = c.progress.static_energy.empty()
                                   ? s.translational_only
                                   : c.progress.static_energy == static_energy_name(true);
    const double e = core::mobile_kinetic_energy(c.particles, translational);
    r.ke_per_grain = r.grains > 0 ? e / static_cast<double>(r.grains) : 0.0;
    const auto top = core::most_energetic(c.particles, translational);
    if (top.share > 0) {
      r.top_grain_id = c.particles.id[top.index];
      r.top_grain_share = top.share;
      r.top_grain_rotational_share = top.rotational_share;
    }
    r.message = c.progress.message;
    note_static_energy(s, c.progress.static_energy, c.progress.static_energy_since, r);
  } catch (const std::exception& e) {
    // being replaced as we read it is not possible (checkpoints are renamed into place), so
    // this is a damaged file: `forceline run --restart-corrupt` starts it again
    r.kind = Kind::unreadable;
    r.message = e.what();
  }
  return r;
}

long long count_of(const EnsembleStatus& s, Kind k) {
  return std::count_if(s.rows.begin(), s.rows.end(),
                       [k](const RealisationStatus& r) { return r.kind == k; });
}

double total_wall_seconds(const EnsembleStatus& s) {
  double wall = 0;
  for (const auto& r : s.rows) wall += r.wall_seconds;
  return wall;
}

std::string seconds_text(double s) {
  char b[32];
  if (s < 120)
    std::snprintf(b, sizeof b, "%.0f s", s);
  else if (s < 7200)
    std::snprintf(b, sizeof b, "%.1f min", s / 60);
  else
    std::snprintf(b, sizeof b, "%.2f h", s / 3600);
  return b;
}

}  // namespace

const char* to_string(Kind k) {
  switch (k) {
    case Kind::static_state:
      return "static";
    case Kind::not_static:
      return "not static";
    case Kind::running:
      return "running";
    case Kind::paused:
      return "paused";
    case Kind::unreadable:
      return "unreadable";
    case Kind::not_started:
      return "not started";
  }
  return "?";
}

EnsembleStatus ensemble_status(const std::string& dir) {
  const fs::path copy = fs::path(dir) / "experiment.json";
  if (!fs::is_directory(dir)) throw std::invalid_argument(dir + ": no such folder");
  if (!fs::exists(copy))
    throw std::invalid_argument(dir +
                                ": not an ensemble folder (no experiment.json; `forceline "
                                "run EXPERIMENT.json --out " +
                                dir + "` makes one)");
  const Experiment e = read_experiment(copy.string());
  EnsembleStatus s;
  s.dir = dir;
  s.experiment_name = e.name;
  s.static_threshold = e.static_threshold;
  s.static_window = e.static_window;
  s.max_time = e.max_time;
  s.translational_only = e.static_translational_only;
  const fs::path meta = fs::path(dir) / "ensemble.json";
  if (fs::exists(meta))
    s.realisations = io::load_json_file(meta.string()).value("realisations", std::int64_t{0});
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.is_directory())
      s.realisations =
          std::max(s.realisations, realisation_index(entry.path().filename().string()) + 1);
  for (std::int64_t k = 0; k < s.realisations; ++k) s.rows.push_back(one(s, dir, k));
  return s;
}

nlohmann::json to_json(const EnsembleStatus& s) {
  nlohmann::json j;
  j["dir"] = s.dir;
  j["experiment"] = s.experiment_name;
  j["realisations"] = s.realisations;
  j["static_threshold"] = s.static_threshold;
  j["static_window"] = s.static_window;
  j["max_time"] = s.max_time;
  j["energy"] = static_energy_name(s.translational_only);
  nlohmann::json counts = nlohmann::json::object();
  for (Kind k : {Kind::static_state, Kind::not_static, Kind::running, Kind::paused,
                 Kind::unreadable, Kind::not_started})
    counts[to_string(k)] = count_of(s, k);
  j["counts"] = counts;
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& r : s.rows) {
    nlohmann::json o = {{"realisation", r.index}, {"status", to_string(r.kind)}};
    if (r.kind != Kind::not_started && r.kind != Kind::unreadable) {
      o["from"] = r.has_checkpoint ? "checkpoint" : "state";
      o["time"] = r.time;
      o["steps"] = r.steps;
      o["grains"] = r.grains;
      o["inserted"] = r.inserted;
      o["wall_seconds"] = r.wall_seconds;
    }
    if (r.ke_per_grain >= 0) o["ke_per_grain"] = r.ke_per_grain;
    if (r.top_grain_id >= 0)
      o["most_energetic_grain"] = {{"id", r.top_grain_id},
                                   {"share", r.top_grain_share},
                                   {"rotational_share", r.top_grain_rotational_share}};
    if (r.checkpoint_age >= 0) o["checkpoint_age_seconds"] = r.checkpoint_age;
    if (!r.message.empty()) o["message"] = r.message;
    if (!r.static_energy.empty()) {
      o["energy"] = r.static_energy;
      o["energy_since"] = r.static_energy_since;
    }
    rows.push_back(o);
  }
  j["wall_seconds"] = total_wall_seconds(s);
  j["per_realisation"] = rows;
  return j;
}

std::string format_status(const EnsembleStatus& s) {
  std::string out;
  char b[512];
  std::snprintf(b, sizeof b,
                "%s: experiment '%s', %lld realisations; static when the %s kinetic energy per "
                "grain stays below %g for %g time units, max_time %g\n",
                s.dir.c_str(), s.experiment_name.c_str(), static_cast<long long>(s.realisations),
                static_energy_name(s.translational_only), s.static_threshold, s.static_window,
                s.max_time);
  out += b;
  std::snprintf(b, sizeof b, "%6s  %-11s %10s %11s %7s %8s %9s %9s  %s\n", "k", "status", "time",
                "steps", "grains", "inserted", "KE/grain", "wall", "note");
  out += b;
  for (const auto& r : s.rows) {
    if (r.kind == Kind::not_started || r.kind == Kind::unreadable ||
        (r.kind == Kind::running && !r.has_checkpoint)) {
      const std::string note = r.kind == Kind::running ? "no checkpoint yet" : r.message;
      std::snprintf(b, sizeof b, "%6lld  %-11s %10s %11s %7s %8s %9s %9s  %s\n",
                    static_cast<long long>(r.index), to_string(r.kind), "", "", "", "", "", "",
                    note.c_str());
      out += b;
      continue;
    }
    char ke[32] = "";
    if (r.ke_per_grain >= 0) std::snprintf(ke, sizeof ke, "%.2e", r.ke_per_grain);
    std::string note;
    if (r.has_checkpoint) {
      note = "checkpoint written " + seconds_text(r.checkpoint_age) + " ago";
      // one grain holding most of the energy: the static test waits on it, not on the packing
      if (r.top_grain_id >= 0 && r.top_grain_share >= 0.5) {
        char h[192];
        std::snprintf(h, sizeof h,
                      "; %.4g %% of the %s kinetic energy in grain id %lld (%.0f %% of its own "
                      "rotational)",
                      100 * r.top_grain_share,
                      r.static_energy.empty() ? static_energy_name(s.translational_only)
                                              : r.static_energy.c_str(),
                      static_cast<long long>(r.top_grain_id), 100 * r.top_grain_rotational_share);
        note += h;
      }
    } else if (r.kind == Kind::not_static)
      note = r.message;
    if (!r.static_energy.empty()) {
      char h[160];
      std::snprintf(h, sizeof h, "%s%s kinetic energy test since t = %.2f",
                    note.empty() ? "" : "; ", r.static_energy.c_str(), r.static_energy_since);
      note += h;
    }
    std::snprintf(b, sizeof b, "%6lld  %-11s %10.2f %11lld %7lld %8lld %9s %9s  %s\n",
                  static_cast<long long>(r.index), to_string(r.kind), r.time,
                  static_cast<long long>(r.steps), static_cast<long long>(r.grains),
                  static_cast<long long>(r.inserted), ke, seconds_text(r.wall_seconds).c_str(),
                  note.c_str());
    out += b;
  }
  std::snprintf(b, sizeof b,
                "%lld static, %lld not static, %lld running, %lld paused, %lld unreadable, %lld "
                "not started; %s of wall time spent on them\n",
                count_of(s, Kind::static_state), count_of(s, Kind::not_static),
                count_of(s, Kind::running), count_of(s, Kind::paused),
                count_of(s, Kind::unreadable), count_of(s, Kind::not_started),
                seconds_text(total_wall_seconds(s)).c_str());
  out += b;
  return out;
}

}  // namespace forceline::ensemble
