#pragma once
// Helpers of the ensemble tests: a tiny experiment that reaches its static state in about
// half a second, bitwise comparison of state files, and running the forceline binary.
#include <doctest/doctest.h>
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "ensemble/checkpoint_file.hpp"
#include "ensemble/ensemble_runner.hpp"
#include "ensemble/realisation_runner.hpp"
#include "ensemble/state_file.hpp"

namespace forceline::test {

namespace fs = std::filesystem;

// 30 grains rained into a 2-D box 9 d_p wide (three fills), softer contacts (kn = 2e4,
// dt = 4e-4, still 20+ steps per contact) and a looser static threshold so that a
// realisation takes ~25 time units and well under a second.
inline nlohmann::json tiny_box() {
  return nlohmann::json::parse(R"({
    "name": "tiny_box", "geometry": "silo", "dimension": 2, "seed": 5,
    "contact": {"kn": 2e4}, "dt": 4e-4,
    "box": {"lo": [-5, -1, -1], "hi": [5, 1, 20]},
    "walls": [{"type": "plane", "name": "floor", "axis": "z", "position": 0},
              {"type": "plane", "name": "left", "axis": "x", "position": -4.5},
              {"type": "plane", "name": "right", "axis": "x", "position": 4.5}],
    "deposition": {"region": {"shape": "cuboid", "x": [-4, 4], "z": [7, 13]},
                   "solid_fraction": 0.2, "diameter": [0.8, 1.2], "count": 30},
    "stop": {"max_time": 60, "threshold": 1e-7, "window": 0.5}
  })");
}
inline constexpr int kTinyCount = 30;

// Options of a test ensemble: one thread per realisation, no wall-clock checkpoints, log
// lines (to nowhere unless `progress` is set).
inline ensemble::EnsembleOptions ensemble_options(const std::string& experiment,
                                                  const std::string& out, std::int64_t realisations,
                                                  int threads) {
  ensemble::EnsembleOptions o;
  o.experiment = experiment;
  o.out = out;
  o.realisations = realisations;
  o.threads = threads;
  o.threads_per_realisation = 1;
  o.checkpoint_wall = 0;
  o.progress = nullptr;
  o.progress_mode = 0;
  return o;
}

// A fresh folder under the build tree.
inline std::string scratch(const std::string& name) {
  const fs::path p = fs::path(FORCELINE_BINARY_DIR) / "test_scratch" / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

inline std::string write_json(const std::string& path, const nlohmann::json& j) {
  std::ofstream(path) << j.dump(1) << "\n";
  return path;
}

static_assert(offsetof(core::Contact, overlap) == offsetof(core::Contact, nx) + 9 * sizeof(double),
              "the contact comparison below expects nx .. overlap contiguous");

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// Every dataset of two final states is bitwise identical.
inline void check_same_state(const std::string& a, const std::string& b) {
  INFO("comparing " << a << " with " << b);
  const auto sa = ensemble::read_state(a);
  const auto sb = ensemble::read_state(b);
  CHECK(sa.step == sb.step);
  CHECK(std::memcmp(&sa.time, &sb.time, sizeof(double)) == 0);
  CHECK(sa.is_static == sb.is_static);
  CHECK(sa.particles.size() == sb.particles.size());
  sa.particles.for_each_field([&](const char* name, const auto& v, bool) {
    INFO("particles/" << name);
    bool same = false;
    sb.particles.for_each_field([&](const char* other, const auto& w, bool) {
      if constexpr (std::is_same_v<decltype(v), decltype(w)>)
        if (std::strcmp(name, other) == 0) same = same_bits(v, w);
    });
    CHECK(same);
  });
  REQUIRE(sa.contacts.size() == sb.contacts.size());
  std::size_t differing = 0;
  for (std::size_t k = 0; k < sa.contacts.size(); ++k) {
    const auto &p = sa.contacts[k], &q = sb.contacts[k];
    // nx .. overlap: ten contiguous doubles (the struct has padding before them)
    if (p.i != q.i || p.j != q.j || p.wall != q.wall ||
        std::memcmp(&p.nx, &q.nx, 10 * sizeof(double)) != 0)
      ++differing;
  }
  CHECK(differing == 0);
  REQUIRE(sa.wall_forces.size() == sb.wall_forces.size());
  for (std::size_t w = 0; w < sa.wall_forces.size(); ++w)
    CHECK(std::memcmp(sa.wall_forces[w].data(), sb.wall_forces[w].data(), 3 * sizeof(double)) == 0);
  CHECK(sa.record.retained == sb.record.retained);
  CHECK(sa.record.removed == sb.record.removed);
}

// Realisation `index` of `e` continued from the checkpoint `c` read back from a file, as
// `forceline run` resumes one (the simulation, depositor and protocol state restored).
inline ensemble::RealisationRunner resume_from(const ensemble::Experiment& e, std::int64_t index,
                                               ensemble::Checkpoint c) {
  core::Simulation sim(e.model, std::move(c.particles), c.dynamic);
  core::Depositor dep(e.deposition, c.provenance.seed);
  dep.restore(c.depositor.inserted, c.depositor.fills, c.depositor.next_id, c.depositor.last_time,
              c.depositor.rng);
  return ensemble::RealisationRunner(e, index, std::move(sim), std::move(dep), c.progress);
}

// Every particle field of two simulations is bitwise identical.
inline void check_same_particles(const core::Particles& pa, const core::Particles& pb) {
  REQUIRE(pa.size() == pb.size());
  pa.for_each_field([&](const char* name, const auto& v, bool) {
    pb.for_each_field([&](const char* other, const auto& w, bool) {
      if constexpr (std::is_same_v<decltype(v), decltype(w)>)
        if (std::strcmp(name, other) == 0) {
          INFO("field " << name);
          CHECK(same_bits(v, w));
        }
    });
  });
}

inline std::string forceline_binary() {
  return std::string(FORCELINE_BINARY_DIR) + "/apps/forceline";
}

// What a child gets besides its arguments: environment variables ("NAME=VALUE") and a
// file size limit in bytes (RLIMIT_FSIZE, as `ulimit -f`; < 0: none).
struct SpawnExtra {
  std::vector<std::string> env;
  long long file_size_limit = -1;
};

// Starts `forceline ARGS...` with stdout and stderr appended to `log`.
inline pid_t spawn(const std::vector<std::string>& args, const std::string& log,
                   const SpawnExtra& extra = {}) {
  const std::string bin = forceline_binary();
  std::vector<std::string> all{bin};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
    }
    for (const auto& e : extra.env) putenv(const_cast<char*>(e.c_str()));
    if (extra.file_size_limit >= 0) {
      const rlimit lim{static_cast<rlim_t>(extra.file_size_limit),
                       static_cast<rlim_t>(extra.file_size_limit)};
      setrlimit(RLIMIT_FSIZE, &lim);
    }
    execv(bin.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

// Exit status of a finished child: its code, or 128 + signal.
inline int wait_exit(pid_t pid) {
  int st = 0;
  waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

// Runs `forceline ARGS...` to the end; its exit status (stdout and stderr into `log`).
inline int run_forceline(const std::vector<std::string>& args, const std::string& log,
                         const SpawnExtra& extra = {}) {
  return wait_exit(spawn(args, log, extra));
}

// XORs one byte of a file at `offset` (a damaged payload or header).
inline void flip_byte(const std::string& path, std::uint64_t offset, char mask = 0x5a) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekg(static_cast<std::streamoff>(offset));
  char c = 0;
  f.read(&c, 1);
  c = static_cast<char>(c ^ mask);
  f.seekp(static_cast<std::streamoff>(offset));
  f.write(&c, 1);
}

// Every file below `dir` with its size and modification time: "nothing new, nothing changed".
inline std::map<std::string, std::pair<std::uintmax_t, fs::file_time_type>> listing(
    const std::string& dir) {
  std::map<std::string, std::pair<std::uintmax_t, fs::file_time_type>> m;
  for (const auto& f : fs::recursive_directory_iterator(dir))
    if (f.is_regular_file()) m[f.path().string()] = {f.file_size(), f.last_write_time()};
  return m;
}

inline std::string read_text(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

// Debian's python3 has h5py; a pyenv python3 earlier on PATH may not: try both. Empty when
// neither imports it (FORCELINE_REQUIRE_H5PY=1, set by CI, makes that a failure).
inline std::string python_with_h5py() {
  for (const char* py : {"python3", "/usr/bin/python3"})
    if (std::system((std::string(py) + " -c 'import h5py' > /dev/null 2>&1").c_str()) == 0)
      return py;
  const char* req = std::getenv("FORCELINE_REQUIRE_H5PY");
  if (req && std::string(req) == "1")
    FAIL("h5py is required (FORCELINE_REQUIRE_H5PY=1) but cannot be imported");
  MESSAGE(
      "SKIPPED: h5py not installed (python3-h5py); set FORCELINE_REQUIRE_H5PY=1 to make this a "
      "failure");
  return "";
}

// Runs a Python script with h5py on `args`; false (and a message) when it fails.
inline bool run_h5py(const std::string& python, const std::string& script,
                     const std::string& args) {
  const std::string path = fs::path(args.substr(0, args.find(' '))).parent_path() / "with_h5py.py";
  std::ofstream(path) << script;
  const std::string log = path + ".log";
  const int rc = std::system((python + " " + path + " " + args + " > " + log + " 2>&1").c_str());
  INFO(read_text(log));
  CHECK(rc == 0);
  return rc == 0;
}

// The static state of realisation 0 of experiment `e`, with its contacts.
inline ensemble::ParticleState tiny_state(const ensemble::Experiment& e) {
  ensemble::RealisationRunner r(e, 0);
  const auto res = r.run();
  REQUIRE(res.is_static);
  r.simulation().evaluate_contacts();
  auto s = ensemble::capture_state(r.simulation(), e.planar);
  s.provenance.experiment = e.source;
  s.provenance.seed = r.seed();
  s.is_static = true;
  s.message = res.message;
  s.record.retained = res.retained;
  return s;
}

}  // namespace forceline::test
