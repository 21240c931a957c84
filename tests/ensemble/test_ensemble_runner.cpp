// The ensemble runner: final static states are bitwise identical whether the ensemble runs
// uninterrupted, with another checkpoint interval, 1 or 2 realisations at a time, in
// shards, or killed (SIGTERM, then SIGKILL at random moments) and resumed each time;
// corrupt checkpoints are reported by name while the other realisations finish; finished
// states are never overwritten.
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <functional>
#include <random>
#include <set>
#include <thread>

#include "ensemble/checkpoint_file.hpp"
#include "ensemble/ensemble_runner.hpp"
#include "ensemble/state_file.hpp"
#include "ensemble_support.hpp"
#include "io/hdf5_file.hpp"

using namespace forceline;
namespace fs = std::filesystem;
using Status = ensemble::RealisationOutcome::Status;

namespace {

constexpr int kN = 4;  // realisations in the test ensembles

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

std::string state_of(const std::string& dir, std::int64_t k) {
  return ensemble::realisation_dir(dir, k) + "/state.h5";
}
std::string checkpoint_of(const std::string& dir, std::int64_t k) {
  return ensemble::realisation_dir(dir, k) + "/checkpoint.h5";
}

ensemble::EnsembleOptions options(const std::string& experiment, const std::string& out,
                                  int threads) {
  auto o = test::ensemble_options(experiment, out, kN, threads);
  o.progress = std::fopen((out + ".log").c_str(), "a");
  return o;
}

ensemble::EnsembleReport run(ensemble::EnsembleOptions o) {
  auto r = ensemble::run_ensemble(o);
  std::fclose(o.progress);
  return r;
}

// The reference: the tiny-box ensemble run uninterrupted, one realisation at a time, with
// no checkpoints at all. Computed once per process (ctest runs test cases as separate
// processes, two at a time: hence a folder per process, removed at exit).
struct ScratchOwner {
  std::string path;
  ~ScratchOwner() {
    std::error_code ec;
    if (!path.empty()) fs::remove_all(path, ec);
  }
};

const std::string& reference() {
  static ScratchOwner owner;
  static const std::string dir = [] {
    const std::string base = test::scratch("ens_reference_" + std::to_string(getpid()));
    owner.path = base;
    const std::string exp = test::write_json(base + "/tiny_box.json", test::tiny_box());
    const std::string out = base + "/out";
    const auto rep = run(options(exp, out, 1));
    REQUIRE(rep.ok());
    REQUIRE(rep.done == kN);
    return out;
  }();
  return dir;
}

void check_same_ensemble(const std::string& a, const std::string& b) {
  for (int k = 0; k < kN; ++k) test::check_same_state(state_of(a, k), state_of(b, k));
}

// A checkpoint of a realisation past step 0 that is still inserting grains.
bool depositing(const ensemble::Checkpoint& c) {
  return c.dynamic.step > 0 && c.depositor.inserted < test::kTinyCount;
}

// (realisation, step) of every depositing checkpoint in `out` now.
std::set<std::pair<int, std::int64_t>> depositing_checkpoints(const std::string& out) {
  std::set<std::pair<int, std::int64_t>> s;
  for (int k = 0; k < kN; ++k) {
    const std::string p = checkpoint_of(out, k);
    if (!fs::exists(p)) continue;
    try {
      const auto c = ensemble::read_checkpoint(p);
      if (depositing(c)) s.insert({k, c.dynamic.step});
    } catch (const std::exception&) {
      // replaced while being read: the next poll sees the new one
    }
  }
  return s;
}

// Runs `o`, stopped (o.stop, as by SIGTERM) as soon as realisation 0 has a checkpoint.
ensemble::EnsembleReport run_to_first_checkpoint(ensemble::EnsembleOptions o) {
  std::atomic<bool> stop{false};
  const std::string checkpoint = checkpoint_of(o.out, 0);
  std::thread watcher([&] {
    const auto t0 = std::chrono::steady_clock::now();
    while (!stop && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(30)) {
      if (fs::exists(checkpoint)) stop = true;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  });
  o.stop = &stop;
  auto rep = run(o);
  watcher.join();
  return rep;
}

}  // namespace

TEST_CASE("the reference ensemble: every realisation static, a summary, an experiment copy") {
  const std::string& out = reference();
  for (int k = 0; k < kN; ++k) {
    const auto s = ensemble::read_state(state_of(out, k));
    CHECK(s.is_static);
    CHECK(s.provenance.realisation == k);
    CHECK(s.provenance.seed == ensemble::realisation_seed(5, k));
    CHECK(s.record.retained == test::kTinyCount);
    CHECK(s.record.coordination > 2.0);  // a frictional packing under gravity
    CHECK(!fs::exists(checkpoint_of(out, k)));
    CHECK(fs::exists(ensemble::realisation_dir(out, k) + "/state.xdmf"));
  }
  // realisations differ from each other
  CHECK(ensemble::read_state(state_of(out, 0)).particles.x !=
        ensemble::read_state(state_of(out, 1)).particles.x);
  const auto summary = nlohmann::json::parse(test::read_text(out + "/summary.json"));
  CHECK(summary["finished"] == kN);
  CHECK(summary["static"] == kN);
  CHECK(summary["per_realisation"].size() == kN);
  CHECK(summary["mean"]["particles"] == static_cast<double>(test::kTinyCount));
  CHECK(summary["mean"]["coordination"].get<double>() > 2.0);
  CHECK(summary["steps"].get<std::int64_t>() > 0);
  CHECK(nlohmann::json::parse(test::read_text(out + "/experiment.json")) == test::tiny_box());
}

TEST_CASE("--realisations below an ensemble's count says so and runs (here: skips) all") {
  const std::string base = test::scratch("ens_fewer_" + std::to_string(getpid()));
  ScratchOwner owner{base};
  const std::string out = base + "/out";
  fs::copy(reference(), out, fs::copy_options::recursive);
  auto o = options(out + "/experiment.json", out, 1);
  o.realisations = 2;
  const auto rep = run(o);
  CHECK(rep.skipped == kN);  // the four finished ones, none dropped
  const std::string log = test::read_text(out + ".log");
  CHECK_MESSAGE(contains(log, "already holds 4 realisations"), log);
  CHECK(contains(log, "not --realisations 2"));
}

TEST_CASE("a folder left half tidied by a kill after its state was written is finished") {
  // A SIGKILL between the rename of state.h5 and the removal of the checkpoint it replaces
  // left both (the random-kill test below hit it in 2 of 60 runs), one before the XDMF was
  // written leaves none, and one inside the XDMF's write leaves its temporary. The rerun
  // skips the realisation and finishes its folder.
  const std::string base = test::scratch("ens_half_tidied_" + std::to_string(getpid()));
  ScratchOwner owner{base};
  const std::string out = base + "/out";
  fs::copy(reference(), out, fs::copy_options::recursive);
  const std::string exp = out + "/experiment.json";
  {
    auto o = options(exp, base + "/paused", 1);
    o.realisations = 1;
    o.checkpoint_every = 1.0;
    REQUIRE(run_to_first_checkpoint(o).interrupted == 1);
  }
  fs::copy_file(checkpoint_of(base + "/paused", 0), checkpoint_of(out, 0));
  const std::string xdmf = ensemble::realisation_dir(out, 1) + "/state.xdmf";
  fs::remove(xdmf);
  // the temporary of a killed XDMF write (write_atomically names it .NAME.tmp.PID.N)
  const std::string leftover = ensemble::realisation_dir(out, 2) + "/.state.xdmf.tmp.99999.0";
  std::ofstream(leftover) << "<?xml version=\"1.0\" ?>\n<Xdmf";
  const auto written = fs::last_write_time(state_of(out, 0));
  const auto rep = run(options(exp, out, 1));
  CHECK(rep.skipped == kN);
  CHECK_FALSE(fs::exists(checkpoint_of(out, 0)));
  CHECK_FALSE(fs::exists(leftover));
  REQUIRE(fs::exists(xdmf));
  CHECK(test::read_text(xdmf) ==
        test::read_text(ensemble::realisation_dir(reference(), 1) + "/state.xdmf"));
  CHECK(fs::last_write_time(state_of(out, 0)) == written);  // the states are not rewritten
  check_same_ensemble(reference(), out);
}

TEST_CASE(
    "two at a time with checkpoints every 0.3 time units, and in two shards: bitwise identical") {
  const std::string base = test::scratch("ens_two_at_a_time");
  const std::string exp = test::write_json(base + "/tiny_box.json", test::tiny_box());
  {
    auto o = options(exp, base + "/out", 2);
    o.checkpoint_every = 0.3;
    const auto rep = run(o);
    CHECK(rep.ok());
    CHECK(rep.done == kN);
    check_same_ensemble(reference(), base + "/out");
  }
  {
    // shards 2/2 then 1/2 into one folder, each run one realisation at a time
    for (int shard : {2, 1}) {
      auto o = options(exp, base + "/sharded", 1);
      o.shard = shard;
      o.shards = 2;
      o.checkpoint_every = 1.0;
      const auto rep = run(o);
      CHECK(rep.ok());
      CHECK(rep.done == kN / 2);
      CHECK(fs::exists(base + "/sharded/summary_shard_" + std::to_string(shard) + "_of_2.json"));
    }
    check_same_ensemble(reference(), base + "/sharded");
  }
  // rerunning the same command finds everything done and rewrites nothing
  const auto before = fs::last_write_time(state_of(base + "/out", 0));
  const auto rep = run(options(exp, base + "/out", 2));
  CHECK(rep.skipped == kN);
  CHECK(fs::last_write_time(state_of(base + "/out", 0)) == before);
  // a different experiment is refused
  auto other = test::tiny_box();
  other["seed"] = 6;
  const std::string exp2 = test::write_json(base + "/other.json", other);
  CHECK_THROWS_WITH(run(options(exp2, base + "/out", 2)),
                    doctest::Contains("holds a different experiment"));
}

TEST_CASE("stopped by a time limit, then run on with --max-time: bitwise the run without it") {
  const std::string base = test::scratch("ens_max_time");
  // the reference's experiment but for max_time: at t = 10 every realisation is still
  // settling (they take ~25 time units), so each ends not static there
  auto short_run = test::tiny_box();
  short_run["stop"]["max_time"] = 10;
  const std::string exp = test::write_json(base + "/tiny_box_t10.json", short_run);
  const std::string out = base + "/out";
  {
    const auto rep = run(options(exp, out, 2));
    CHECK(rep.not_static == kN);
    for (int k = 0; k < kN; ++k) {
      const auto s = ensemble::read_state(state_of(out, k));
      CHECK_FALSE(s.is_static);
      CHECK(s.time == doctest::Approx(10).epsilon(1e-3));  // the first check point at t >= 10
      CHECK(contains(s.message, "time limit 10 reached"));
      CHECK(contains(s.message, "--max-time"));
      // the checkpoint of that check point is kept, and is the same step
      REQUIRE(fs::exists(checkpoint_of(out, k)));
      const auto c = ensemble::read_checkpoint(checkpoint_of(out, k));
      CHECK(c.dynamic.step == s.step);
      CHECK(c.progress.time_limited);
    }
  }
  {
    // the same command again: nothing to do, nothing rewritten
    const auto before = fs::last_write_time(state_of(out, 0));
    const auto rep = run(options(exp, out, 2));
    CHECK(rep.skipped == kN);
    CHECK(fs::last_write_time(state_of(out, 0)) == before);
  }
  {
    // a limit no later than where they stopped continues nothing
    auto o = options(exp, out, 2);
    o.max_time = 10;
    CHECK(run(o).skipped == kN);
  }
  {
    // the reference's limit: each goes on from its checkpoint to the static state, the
    // reference's to the bit (its experiment never had the limit at 10)
    auto o = options(exp, out, 2);
    o.max_time = test::tiny_box()["stop"]["max_time"].get<double>();
    const auto rep = run(o);
    CHECK(rep.ok());
    CHECK(rep.done == kN);
    check_same_ensemble(reference(), out);
    for (int k = 0; k < kN; ++k) CHECK_FALSE(fs::exists(checkpoint_of(out, k)));
  }
  {
    // refused before anything is written
    auto o = options(exp, base + "/fresh", 2);
    o.max_time = -1;
    CHECK_THROWS_WITH(run(o), doctest::Contains("--max-time must be a positive number"));
    CHECK_FALSE(fs::exists(base + "/fresh"));
  }
}

namespace {
// Translational kinetic energy per mobile grain of a state, as the static test reads it.
double translational_energy_per_grain(const ensemble::ParticleState& s) {
  const auto& p = s.particles;
  double e = 0;
  std::size_t mobile = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.flags[i] & core::kFrozen) continue;
    ++mobile;
    e += 0.5 * p.mass[i] * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
  }
  return e / static_cast<double>(mobile);
}
}  // namespace

TEST_CASE("--stop-energy translational: from the start as the experiment's, from a time limit on") {
  const std::string base = test::scratch("ens_stop_energy");
  const double threshold = test::tiny_box()["stop"]["threshold"].get<double>();
  // from the start: bitwise the experiment that says "energy": "translational"
  auto translational = test::tiny_box();
  translational["stop"]["energy"] = "translational";
  const std::string exp_tr = test::write_json(base + "/tiny_box_tr.json", translational);
  const std::string exp = test::write_json(base + "/tiny_box.json", test::tiny_box());
  REQUIRE(run(options(exp_tr, base + "/file", 2)).done == kN);
  {
    auto o = options(exp, base + "/override", 2);
    o.stop_energy = "translational";
    REQUIRE(run(o).done == kN);
  }
  check_same_ensemble(base + "/file", base + "/override");
  for (int k = 0; k < kN; ++k) {
    const auto s = ensemble::read_state(state_of(base + "/override", k));
    CHECK(s.record.static_energy == "translational");
    CHECK(s.record.static_energy_since == 0);
    CHECK(contains(s.message, "static: translational kinetic energy"));
    // the reference (total criterion) records its own
    CHECK(ensemble::read_state(state_of(reference(), k)).record.static_energy == "total");
  }

  // from a time limit on: stopped at t = 10 under the total criterion (as in the --max-time
  // test), then continued under the translational one
  auto short_run = test::tiny_box();
  short_run["stop"]["max_time"] = 10;
  const std::string exp10 = test::write_json(base + "/tiny_box_t10.json", short_run);
  const double max_time = test::tiny_box()["stop"]["max_time"].get<double>();
  const double window = test::tiny_box()["stop"]["window"].get<double>();
  for (const std::string name : {"switched_a", "switched_b"}) {
    const std::string out = base + "/" + name;
    REQUIRE(run(options(exp10, out, 2)).not_static == kN);
    auto o = options(exp10, out, 2);
    o.max_time = max_time;
    o.stop_energy = "translational";
    const auto rep = run(o);
    CHECK(rep.done == kN);
    for (int k = 0; k < kN; ++k) {
      const auto s = ensemble::read_state(state_of(out, k));
      const auto ref = ensemble::read_state(state_of(reference(), k));
      INFO("realisation " << k << ": " << s.message);
      CHECK(s.is_static);
      CHECK(s.record.static_energy == "translational");
      CHECK(s.record.static_energy_since == doctest::Approx(10).epsilon(1e-3));
      CHECK(contains(s.message, "measured from t = 10"));
      // the window opens at the switch, no earlier ...
      CHECK(s.time >= s.record.static_energy_since + window - 1e-9);
      // ... and closes no later than the total criterion's (the total energy bounds the
      // translational one, and every reference state is static well after t = 11)
      REQUIRE(ref.time > 10 + window);
      CHECK(s.time <= ref.time);
      CHECK(translational_energy_per_grain(s) < threshold);
    }
  }
  // the same commands give the same bits
  check_same_ensemble(base + "/switched_a", base + "/switched_b");
  // and, this box's kinetic energy being above the threshold at t = 10 under either
  // criterion (no window open at the switch), the translational experiment's from the
  // start, to the bit: the criterion changes where a run stops, never its trajectory
  check_same_ensemble(base + "/file", base + "/switched_a");

  // paused mid-run under the total criterion: refused by name, the checkpoint kept
  const std::string paused = base + "/paused";
  {
    auto a = options(exp, paused, 1);
    a.realisations = 1;
    a.checkpoint_every = 1.0;
    REQUIRE(run_to_first_checkpoint(a).interrupted == 1);
  }
  const auto before = ensemble::read_checkpoint(checkpoint_of(paused, 0));
  CHECK(before.progress.static_energy == "total");
  {
    auto o = options(exp, paused, 1);
    o.realisations = 1;
    o.stop_energy = "translational";
    const auto rep = run(o);
    REQUIRE(rep.failed == 1);
    const std::string& m = rep.outcomes[0].message;
    INFO(m);
    CHECK(contains(m, "cannot continue under the translational kinetic energy test"));
    CHECK(contains(m, "written under the total kinetic energy criterion"));
    CHECK(contains(m, "(--max-time T without --stop-energy)"));
    CHECK(contains(m, "a later --max-time and --stop-energy translational"));
    CHECK_FALSE(contains(m, "--restart-corrupt"));  // not a damaged file
    CHECK_FALSE(fs::exists(state_of(paused, 0)));
    CHECK(ensemble::read_checkpoint(checkpoint_of(paused, 0)).dynamic.step == before.dynamic.step);
  }
  {
    // the other way round: paused under --stop-energy translational, run on without it
    const std::string paused_tr = base + "/paused_translational";
    auto a = options(exp, paused_tr, 1);
    a.realisations = 1;
    a.checkpoint_every = 1.0;
    a.stop_energy = "translational";
    REQUIRE(run_to_first_checkpoint(a).interrupted == 1);
    CHECK(ensemble::read_checkpoint(checkpoint_of(paused_tr, 0)).progress.static_energy ==
          "translational");
    auto o = options(exp, paused_tr, 1);
    o.realisations = 1;
    const auto rep = run(o);
    REQUIRE(rep.failed == 1);
    const std::string& m = rep.outcomes[0].message;
    INFO(m);
    CHECK(contains(m, "cannot continue under the total kinetic energy test"));
    CHECK(contains(m, "(--max-time T --stop-energy translational)"));
    CHECK(contains(m, "a later --max-time without --stop-energy"));
  }
  {
    // a bad name is refused before anything is written
    auto o = options(exp, base + "/fresh", 2);
    o.stop_energy = "rotational";
    CHECK_THROWS_WITH(run(o), doctest::Contains("--stop-energy must be total or translational"));
    CHECK_FALSE(fs::exists(base + "/fresh"));
  }
}

TEST_CASE(
    "killed by SIGTERM and then by SIGKILL at random moments, resumed each time: bitwise "
    "identical") {
  const std::string base = test::scratch("ens_killed");
  const std::string exp = test::write_json(base + "/tiny_box.json", test::tiny_box());
  const std::string out = base + "/out";
  const std::string log = base + "/forceline.log";
  const std::vector<std::string> args = {"run",
                                         exp,
                                         "--out",
                                         out,
                                         "--realisations",
                                         std::to_string(kN),
                                         "--threads",
                                         "2",
                                         "--checkpoint-every",
                                         "0.25",
                                         "--log"};
  // kill delays from a fixed seed, so a failure can be replayed
  std::mt19937 rng(20240613);
  std::uniform_int_distribution<int> delay_ms(40, 350);
  int sigkills = 0, launches = 0;
  bool resumed_depositing_after_sigkill = false;
  bool after_sigkill = false;
  auto poll_until = [&](pid_t pid, const std::function<bool()>& ready) {
    const auto t0 = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20)) {
      if (waitpid(pid, nullptr, WNOHANG) == pid) return false;  // exited already (reaped)
      if (ready()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return false;
  };
  for (;;) {
    REQUIRE(launches < 20);
    // what the next process will resume from
    const auto from = depositing_checkpoints(out);
    if (after_sigkill && !from.empty()) resumed_depositing_after_sigkill = true;
    const pid_t pid = test::spawn(args, log);
    ++launches;
    if (launches == 1) {
      // SIGTERM once a realisation has a checkpoint mid-deposition: a clean exit (143)
      REQUIRE(poll_until(pid, [&] { return !depositing_checkpoints(out).empty(); }));
      kill(pid, SIGTERM);
      CHECK(test::wait_exit(pid) == 128 + SIGTERM);
      CHECK(contains(test::read_text(log), "interrupted; checkpoints written"));
      for (int k = 0; k < kN; ++k)  // everything on disk is readable
        if (fs::exists(checkpoint_of(out, k)))
          CHECK_NOTHROW(ensemble::read_checkpoint(checkpoint_of(out, k)));
      continue;
    }
    if (launches == 2) {
      // SIGKILL right after a newer mid-deposition checkpoint appears
      const bool seen = poll_until(pid, [&] {
        for (const auto& c : depositing_checkpoints(out))
          if (!from.count(c)) return true;
        return false;
      });
      if (seen) {
        kill(pid, SIGKILL);
        CHECK(test::wait_exit(pid) == 128 + SIGKILL);
        ++sigkills;
        after_sigkill = true;
        continue;
      }
      REQUIRE(false);  // the run ended before any new checkpoint mid-deposition
    }
    if (sigkills < 6) {
      std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms(rng)));
      if (kill(pid, SIGKILL) == 0) {
        const int rc = test::wait_exit(pid);
        if (rc == 128 + SIGKILL) {
          ++sigkills;
          after_sigkill = true;
          continue;
        }
        CHECK(rc == 0);  // finished just before the kill
        break;
      }
    }
    const int rc = test::wait_exit(pid);
    INFO(test::read_text(log));
    CHECK(rc == 0);
    break;
  }
  MESSAGE(launches << " launches, " << sigkills << " SIGKILLs");
  CHECK(sigkills >= 2);
  CHECK(resumed_depositing_after_sigkill);
  const std::string l = test::read_text(log);
  CHECK(contains(l, "resumed from checkpoint"));
  check_same_ensemble(reference(), out);
  for (int k = 0; k < kN; ++k) CHECK(!fs::exists(checkpoint_of(out, k)));
  // no temporary files left behind by the kills
  for (const auto& f : fs::recursive_directory_iterator(out))
    CHECK_MESSAGE(f.path().filename().string().find(".tmp.") == std::string::npos,
                  f.path().string());
}

TEST_CASE("corrupt checkpoints (truncated, a flipped payload byte) are named, the others finish") {
  const std::string base = test::scratch("ens_corrupt");
  const std::string exp = test::write_json(base + "/tiny_box.json", test::tiny_box());
  const std::string out = base + "/out";
  // stop the ensemble once every realisation has a checkpoint
  {
    std::atomic<bool> stop{false};
    std::thread watcher([&] {
      const auto t0 = std::chrono::steady_clock::now();
      while (!stop && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(30)) {
        bool all = true;
        for (int k = 0; k < kN; ++k) all = all && fs::exists(checkpoint_of(out, k));
        if (all) stop = true;
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    });
    auto o = options(exp, out, kN);
    o.checkpoint_every = 0.2;
    o.stop = &stop;
    const auto rep = run(o);
    watcher.join();
    REQUIRE(rep.interrupted == kN);
  }
  const std::string truncated = checkpoint_of(out, 0), flipped = checkpoint_of(out, 1);
  fs::resize_file(truncated, fs::file_size(truncated) / 2);
  {
    // a byte in the middle of the stored payload of /particles/x
    std::uint64_t at = 0;
    {
      auto f = io::h5::File::open(flipped);
      const auto chunks = f.root().group("particles").storage("x");
      REQUIRE(chunks.size() == 1);
      at = chunks[0].first + chunks[0].second / 2;
    }
    test::flip_byte(flipped, at, 0x10);
  }
  const std::string bytes_truncated = test::read_text(truncated),
                    bytes_flipped = test::read_text(flipped);

  // the command line: errors named, exit status 1, the others finished
  const std::string log = base + "/cli.log";
  const int rc =
      test::wait_exit(test::spawn({"run", exp, "--out", out, "--threads", "2", "--log"}, log));
  const std::string l = test::read_text(log);
  INFO(l);
  CHECK(rc == 1);
  CHECK(contains(l, "realisation 0 failed: cannot resume: " + truncated));
  CHECK(contains(l, "truncated"));
  CHECK(contains(l, "realisation 1 failed: cannot resume: " + flipped + ": /particles/x"));
  CHECK(contains(l, "checksum"));
  CHECK(contains(l, "--restart-corrupt"));
  for (int k = 2; k < kN; ++k) test::check_same_state(state_of(reference(), k), state_of(out, k));
  CHECK(!fs::exists(state_of(out, 0)));
  // the bad files are left exactly as they were
  CHECK(test::read_text(truncated) == bytes_truncated);
  CHECK(test::read_text(flipped) == bytes_flipped);
  const auto summary = nlohmann::json::parse(test::read_text(out + "/summary.json"));
  CHECK(summary["failed"] == nlohmann::json::array({0, 1}));

  // asked to, the runner sets them aside and starts them again: the same static states
  auto o = options(exp, out, 2);
  o.restart_corrupt = true;
  const auto rep = run(o);
  CHECK(rep.ok());
  CHECK(rep.done == 2);
  CHECK(rep.skipped == kN - 2);
  CHECK(fs::exists(truncated + ".corrupt"));
  check_same_ensemble(reference(), out);

  // a damaged finished state is reported and never overwritten
  const std::string state = state_of(out, 3);
  fs::resize_file(state, fs::file_size(state) - 100);
  const std::string damaged = test::read_text(state);
  const auto rep2 = run(options(exp, out, 2));
  CHECK(rep2.failed == 1);
  CHECK(contains(rep2.outcomes[3].message, "finished state unreadable: " + state));
  CHECK(test::read_text(state) == damaged);
}

TEST_CASE("snapshots during deposition at the requested times leave the run undisturbed") {
  const std::string base = test::scratch("ens_snapshots");
  auto j = test::tiny_box();
  j["snapshots"] = {{"times", {0.5, 2.0, 6.0}}};
  const std::string exp = test::write_json(base + "/tiny_box.json", j);
  auto o = options(exp, base + "/out", 2);
  o.realisations = 1;
  o.checkpoint_every = 0.7;
  REQUIRE(run(o).ok());
  const std::string dir = ensemble::realisation_dir(base + "/out", 0);
  const double times[] = {0.5, 2.0, 6.0};
  for (int s = 0; s < 3; ++s) {
    const auto snap = ensemble::read_state(dir + "/snapshot_000" + std::to_string(s) + ".h5");
    CHECK(snap.kind == "snapshot");
    CHECK(snap.time >= times[s] - 1e-9);
    CHECK(snap.time < times[s] + 0.011);  // the first check point (every 0.01) at or after it
    CHECK(snap.particles.size() > 0);
    if (s == 2) CHECK(!snap.contacts.empty());  // grains have landed by t = 6
  }
  CHECK(!fs::exists(dir + "/snapshot_0003.h5"));
  // the final state equals the reference's (the experiment JSON differs only by "snapshots")
  test::check_same_state(state_of(reference(), 0), state_of(base + "/out", 0));
}

TEST_CASE("two threads per realisation: interrupted and resumed bitwise, another count refused") {
  const std::string base = test::scratch("ens_two_threads_each");
  // 30 grains are too few to keep two threads busy (a barrier per step costs more than the
  // work on a loaded machine), so the run stops at t = 4: stored as not static
  auto j = test::tiny_box();
  j["stop"]["max_time"] = 4.0;
  const std::string exp = test::write_json(base + "/tiny_box.json", j);
  auto o = options(exp, base + "/straight", 2);
  o.realisations = 1;
  o.threads_per_realisation = 2;
  const auto straight = run(o);
  REQUIRE(straight.not_static == 1);
  {
    // the message names the grain that holds the most kinetic energy, as the state has it
    const auto s = ensemble::read_state(state_of(base + "/straight", 0));
    INFO(s.message);
    const auto& p = s.particles;
    std::size_t best = 0;
    double most = -1;
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p.flags[i] & core::kFrozen) continue;
      const double ke =
          0.5 * p.mass[i] * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]) +
          0.2 * p.mass[i] * p.radius[i] * p.radius[i] *
              (p.wx[i] * p.wx[i] + p.wy[i] * p.wy[i] + p.wz[i] * p.wz[i]);
      if (ke > most) most = ke, best = i;
    }
    CHECK(s.message.find("reached before the static state") != std::string::npos);
    CHECK(s.message.find(" % of it in grain id " + std::to_string(p.id[best]) + " at (") !=
          std::string::npos);
  }
  // the same, stopped at its first checkpoint (t = 1, still depositing) and resumed
  const std::string out = base + "/resumed";
  {
    auto a = options(exp, out, 2);
    a.realisations = 1;
    a.threads_per_realisation = 2;
    a.checkpoint_every = 1.0;  // the first at t = 1, mid-deposition
    REQUIRE(run_to_first_checkpoint(a).interrupted == 1);
  }
  const auto c = ensemble::read_checkpoint(checkpoint_of(out, 0));
  CHECK(c.provenance.threads == 2);
  CHECK(c.dynamic.step > 0);
  // bitwise results hold for a fixed thread count, so a resume with 1 is refused
  auto one = options(exp, out, 1);
  one.realisations = 1;
  CHECK_THROWS_WITH(run(one), doctest::Contains("--threads-per-realisation 2"));
  auto two = options(exp, out, 2);
  two.realisations = 1;
  two.threads_per_realisation = 2;
  const auto rep = run(two);
  CHECK(rep.not_static == 1);
  CHECK(c.depositor.inserted < test::kTinyCount);
  test::check_same_state(state_of(base + "/straight", 0), state_of(out, 0));
}

namespace {

// Polls `log` until it holds `text` (true) or `pid` has exited or 120 s have passed.
bool wait_for_line(pid_t pid, const std::string& log, const std::string& text) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120)) {
    if (contains(test::read_text(log), text)) return true;
    if (waitpid(pid, nullptr, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return false;
}

std::vector<std::string> temporaries(const std::string& out) {
  std::vector<std::string> t;
  if (!fs::exists(out)) return t;
  for (const auto& f : fs::recursive_directory_iterator(out))
    if (f.path().filename().string().find(".tmp.") != std::string::npos)
      t.push_back(f.path().string());
  return t;
}

std::vector<std::string> run_args(const std::string& exp, const std::string& out, int n) {
  return {"run",
          exp,
          "--out",
          out,
          "--realisations",
          std::to_string(n),
          "--threads",
          "1",
          "--checkpoint-every",
          "0.25",
          "--log"};
}

// Starts the run with the write hook FORCELINE_TEST_PAUSE_WRITE=spec, waits until it stops
// inside that write and SIGKILLs it there.
void kill_inside_write(const std::vector<std::string>& args, const std::string& log,
                       const std::string& spec) {
  const pid_t pid = test::spawn(args, log, {{"FORCELINE_TEST_PAUSE_WRITE=" + spec}});
  const std::string stage = spec.substr(0, spec.find(':'));
  const bool paused = wait_for_line(pid, log, "test pause at '" + stage + "'");
  kill(pid, SIGKILL);
  const int rc = test::wait_exit(pid);
  INFO(test::read_text(log));
  REQUIRE(paused);
  CHECK(rc == 128 + SIGKILL);
}

}  // namespace

TEST_CASE(
    "SIGKILL inside a checkpoint or state write, at every stage: the last good checkpoint is "
    "kept, finished states are untouched, the resumed run is bitwise identical") {
  const std::string base = test::scratch("ens_kill_in_write");
  const std::string exp = test::write_json(base + "/tiny_box.json", test::tiny_box());
  struct Scenario {
    const char* spec;  // STAGE:NAME:N of the write hook
    int realisations;
    bool checkpoint_left;  // a checkpoint.h5 must be on disk after the kill
    bool temporary_left;   // and the half-done temporary beside it
  };
  const Scenario scenarios[] = {
      {"fill:checkpoint.h5:1", 1, false, true},  // the first checkpoint: nothing to keep
      {"fill:checkpoint.h5:3", 1, true, true},   // the second is kept
      {"rename:checkpoint.h5:3", 1, true, true},
      {"renamed:checkpoint.h5:3", 1, true, false},  // the third is in place
      {"fill:state.h5:1", 1, true, true},           // the final state half written
      {"rename:state.h5:2", 2, true, true},         // realisation 0 finished before
      {"rename:ensemble.json:1", 1, false, true},   // DIR's own files (kills at start-up)
  };
  double kept_time[2] = {-1, -1};  // checkpoint times left by fill:3 and renamed:3
  for (const auto& sc : scenarios) {
    INFO(sc.spec);
    std::string name = sc.spec;
    std::replace(name.begin(), name.end(), ':', '_');
    const std::string out = base + "/" + name;
    const std::string log = out + ".log";
    kill_inside_write(run_args(exp, out, sc.realisations), log, sc.spec);
    const std::int64_t k = sc.realisations - 1;  // the realisation killed mid-write
    const std::string ckpt = checkpoint_of(out, k);
    CHECK(fs::exists(ckpt) == sc.checkpoint_left);
    if (sc.checkpoint_left) {
      const auto c = ensemble::read_checkpoint(ckpt);  // whole and valid
      if (std::string(sc.spec) == "fill:checkpoint.h5:3") kept_time[0] = c.dynamic.time;
      if (std::string(sc.spec) == "renamed:checkpoint.h5:3") kept_time[1] = c.dynamic.time;
    }
    CHECK(temporaries(out).size() == (sc.temporary_left ? 1u : 0u));
    CHECK(!fs::exists(state_of(out, k)));
    std::string finished;
    if (k > 0) finished = test::read_text(state_of(out, 0));
    // the same command again, no hook: it cleans up and resumes
    const int rc = test::run_forceline(run_args(exp, out, sc.realisations), log);
    const std::string l = test::read_text(log);
    INFO(l);
    CHECK(rc == 0);
    CHECK(contains(l, sc.checkpoint_left ? "resumed from checkpoint" : "started from scratch"));
    for (std::int64_t q = 0; q < sc.realisations; ++q)
      test::check_same_state(state_of(reference(), q), state_of(out, q));
    if (k > 0) CHECK(test::read_text(state_of(out, 0)) == finished);  // not rewritten
    CHECK(temporaries(out).empty());
    CHECK(!fs::exists(ckpt));
  }
  // the write killed before its rename left the older checkpoint, the one after it the newer
  CHECK(kept_time[0] > 0);
  CHECK(kept_time[0] < kept_time[1]);
}

namespace {

// Runs until the second checkpoint is in place and kills the run there: a good checkpoint
// to fall back on. Returns its bytes.
std::string good_checkpoint(const std::string& exp, const std::string& out,
                            const std::string& log) {
  kill_inside_write(run_args(exp, out, 1), log, "renamed:checkpoint.h5:2");
  REQUIRE_NOTHROW(ensemble::read_checkpoint(checkpoint_of(out, 0)));
  return test::read_text(checkpoint_of(out, 0));
}

// The failed run's report, the checkpoint untouched, no temporary left; then the run
// resumed with room again is bitwise the reference.
void check_full_disk_run(const std::string& exp, const std::string& out, const std::string& log,
                         int rc, const std::string& reason, const std::string& kept,
                         const std::function<void()>& make_room) {
  const std::string l = test::read_text(log);
  INFO(l);
  CHECK(rc == 1);
  CHECK(contains(l, "realisation 0 failed: run failed: "));
  CHECK(contains(l, "checkpoint.h5"));
  CHECK(contains(l, "cannot write the file"));
  CHECK(contains(l, reason));
  CHECK(contains(l,
                 "bytes free on its file system; the previous checkpoint.h5, if any, is "
                 "untouched]"));
  CHECK(contains(l, "(the last checkpoint is kept)"));
  CHECK(test::read_text(checkpoint_of(out, 0)) == kept);
  CHECK(temporaries(out).empty());
  CHECK(!fs::exists(state_of(out, 0)));
  make_room();
  CHECK(test::run_forceline(run_args(exp, out, 1), log) == 0);
  CHECK(contains(test::read_text(log), "resumed from checkpoint"));
  test::check_same_state(state_of(reference(), 0), state_of(out, 0));
}

}  // namespace

TEST_CASE("past a file size limit (ulimit -f) a checkpoint write fails cleanly and resumes") {
  const std::string base = test::scratch("ens_fsize");
  const std::string exp = test::write_json(base + "/tiny_box.json", test::tiny_box());
  const std::string out = base + "/out", log = base + "/run.log";
  const std::string kept = good_checkpoint(exp, out, log);
  // half a checkpoint: the next one cannot be written (EFBIG, SIGXFSZ ignored), while the
  // small text files of the run (ensemble.json, the log) still can
  test::SpawnExtra limit;
  limit.file_size_limit = static_cast<long long>(kept.size() / 2);
  const int rc = test::run_forceline(run_args(exp, out, 1), log, limit);
  check_full_disk_run(exp, out, log, rc, std::strerror(EFBIG), kept, [] {});
}

TEST_CASE("on a full disk (a small tmpfs) a checkpoint write fails cleanly and resumes") {
  const std::string base = test::scratch("ens_disk_full");
  const std::string exp = test::write_json(base + "/tiny_box.json", test::tiny_box());
  const std::string disk = base + "/disk";
  fs::create_directories(disk);
  if (std::system(("mount -t tmpfs -o size=4m tmpfs '" + disk + "' 2> /dev/null").c_str()) != 0) {
    MESSAGE(
        "SKIPPED: cannot mount a tmpfs here (needs root and CAP_SYS_ADMIN); the file size "
        "limit test covers the same path");
    return;
  }
  struct Unmount {
    std::string path;
    ~Unmount() { std::system(("umount '" + path + "'").c_str()); }
  } unmount{disk};
  const std::string out = disk + "/out", log = base + "/run.log";
  const std::string kept = good_checkpoint(exp, out, log);
  // fill the file system, leaving half a checkpoint of room
  const std::string filler = disk + "/filler";
  {
    const auto room = fs::space(disk).available;
    REQUIRE(room > kept.size());
    std::ofstream f(filler, std::ios::binary);
    const std::string block(4096, 'x');
    for (std::uintmax_t w = 0; w + block.size() + kept.size() / 2 < room; w += block.size())
      f << block;
  }
  const int rc = test::run_forceline(run_args(exp, out, 1), log);
  check_full_disk_run(exp, out, log, rc, std::strerror(ENOSPC), kept, [&] { fs::remove(filler); });
}
