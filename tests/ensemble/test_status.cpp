// `forceline status DIR`: every kind of realisation an ensemble folder can hold, each
// reported with the figures of its own file, and nothing in the folder written.
#include <doctest/doctest.h>
#include <sys/file.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "core/simulation.hpp"
#include "ensemble/checkpoint_file.hpp"
#include "ensemble/ensemble_runner.hpp"
#include "ensemble/ensemble_status.hpp"
#include "ensemble/state_file.hpp"
#include "ensemble_support.hpp"

using namespace forceline;
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

ensemble::EnsembleReport run_shard(const std::string& exp, const std::string& out, int shard,
                                   std::atomic<bool>* stop = nullptr) {
  auto o = test::ensemble_options(exp, out, 5, 1);
  o.shard = shard;
  o.shards = 5;
  o.checkpoint_every = 1.0;
  o.stop = stop;
  return ensemble::run_ensemble(o);
}

}  // namespace

TEST_CASE("status: static, paused, running, unreadable and not started, each from its own files") {
  const std::string base = test::scratch("status");
  auto j = test::tiny_box();
  const std::string exp = test::write_json(base + "/tiny_box.json", j);
  const std::string out = base + "/out";
  // realisation 0 to its static state; 1 stopped at its first checkpoint (t = 1)
  REQUIRE(run_shard(exp, out, 1).done == 1);
  {
    std::atomic<bool> stop{false};
    const std::string ck = ensemble::realisation_dir(out, 1) + "/checkpoint.h5";
    std::thread watcher([&] {
      const auto t0 = std::chrono::steady_clock::now();
      while (!stop && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(30)) {
        if (fs::exists(ck)) stop = true;
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    });
    const auto rep = run_shard(exp, out, 2, &stop);
    watcher.join();
    REQUIRE(rep.interrupted == 1);
  }
  // realisation 3: a truncated copy of 1's checkpoint; 2: held by a "process" (this one's
  // lock on its folder) with no checkpoint yet; 4: not started
  const std::string r3 = ensemble::realisation_dir(out, 3);
  fs::create_directories(r3);
  fs::copy_file(ensemble::realisation_dir(out, 1) + "/checkpoint.h5", r3 + "/checkpoint.h5");
  fs::resize_file(r3 + "/checkpoint.h5", fs::file_size(r3 + "/checkpoint.h5") / 2);
  const std::string r2 = ensemble::realisation_dir(out, 2);
  fs::create_directories(r2);
  const int lock_fd = ::open((r2 + "/.lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  REQUIRE(lock_fd >= 0);
  REQUIRE(::flock(lock_fd, LOCK_EX | LOCK_NB) == 0);

  const auto before = test::listing(out);
  const auto s = ensemble::ensemble_status(out);
  REQUIRE(s.rows.size() == 5);
  using Kind = ensemble::RealisationStatus::Kind;
  // the static state's own record
  const auto st = ensemble::read_state(ensemble::realisation_dir(out, 0) + "/state.h5");
  CHECK(s.rows[0].kind == Kind::static_state);
  CHECK(s.rows[0].time == st.time);
  CHECK(s.rows[0].steps == st.step);
  CHECK(s.rows[0].grains == st.record.retained);
  CHECK(s.rows[0].grains == test::kTinyCount);  // the tiny box keeps every grain
  // the checkpoint's time, inserted count and the energy the static test reads, per grain
  const auto c = ensemble::read_checkpoint(ensemble::realisation_dir(out, 1) + "/checkpoint.h5");
  CHECK(s.rows[1].kind == Kind::paused);
  CHECK(s.rows[1].time == c.dynamic.time);
  CHECK(s.rows[1].time >= 1.0);
  CHECK(s.rows[1].inserted == c.depositor.inserted);
  double e = 0, top = -1, top_rot = 0;
  std::int64_t n = 0, top_id = -1;
  for (std::size_t i = 0; i < c.particles.size(); ++i) {
    if (c.particles.flags[i] & core::kFrozen) continue;
    const auto k = core::Simulation::kinetic_energy(c.particles, i);
    e += k[0] + k[1];
    ++n;
    if (k[0] + k[1] > top) top = k[0] + k[1], top_rot = k[1], top_id = c.particles.id[i];
  }
  // the grain holding the most energy, and its shares
  CHECK(s.rows[1].top_grain_id == top_id);
  CHECK(s.rows[1].top_grain_share == doctest::Approx(top / e).epsilon(1e-14));
  CHECK(s.rows[1].top_grain_rotational_share == doctest::Approx(top_rot / top).epsilon(1e-14));
  CHECK(s.rows[1].grains == n);
  CHECK(s.rows[1].ke_per_grain == doctest::Approx(e / static_cast<double>(n)).epsilon(1e-14));
  CHECK(s.rows[1].ke_per_grain > j["stop"]["threshold"].get<double>());  // still falling at t = 1
  CHECK(s.rows[1].checkpoint_age >= 0);
  CHECK(s.rows[2].kind == Kind::running);
  CHECK_FALSE(s.rows[2].has_checkpoint);
  CHECK(s.rows[3].kind == Kind::unreadable);
  CHECK(s.rows[3].message.find(r3 + "/checkpoint.h5") != std::string::npos);
  CHECK(s.rows[4].kind == Kind::not_started);
  CHECK(test::listing(out) == before);  // read only

  // the command line: the same as JSON, and the table
  const std::string log = base + "/status.json";
  REQUIRE(test::run_forceline({"status", out, "--json"}, log) == 0);
  const json r = json::parse(test::read_text(log));
  CHECK(r["realisations"] == 5);
  CHECK(r["counts"]["static"] == 1);
  CHECK(r["counts"]["paused"] == 1);
  CHECK(r["counts"]["running"] == 1);
  CHECK(r["counts"]["unreadable"] == 1);
  CHECK(r["counts"]["not started"] == 1);
  CHECK(r["per_realisation"][1]["time"].get<double>() == c.dynamic.time);
  CHECK(r["per_realisation"][1]["from"] == "checkpoint");
  CHECK(r["per_realisation"][1]["most_energetic_grain"]["id"] == top_id);
  const std::string table_log = base + "/status.txt";
  REQUIRE(test::run_forceline({"status", out}, table_log) == 0);
  const std::string table = test::read_text(table_log);
  INFO(table);
  CHECK(table.find("1 static, 0 not static, 1 running, 1 paused, 1 unreadable, 1 not started") !=
        std::string::npos);
  ::close(lock_fd);  // the lock dies with its descriptor: 2 is no longer running
  CHECK(ensemble::ensemble_status(out).rows[2].kind == Kind::not_started);

  // not an ensemble folder: named
  const std::string bad_log = base + "/bad.log";
  CHECK(test::run_forceline({"status", base}, bad_log) == 1);
  CHECK(test::read_text(bad_log).find(base + ": not an ensemble folder") != std::string::npos);
}

TEST_CASE(
    "status: a realisation stopped by its time limit is not static, and running while "
    "--max-time carries it on") {
  const std::string base = test::scratch("status_max_time");
  auto j = test::tiny_box();
  j["stop"]["max_time"] = 5;  // still raining at t = 5
  const std::string exp = test::write_json(base + "/tiny_box_t5.json", j);
  const std::string out = base + "/out";
  auto o = test::ensemble_options(exp, out, 1, 1);
  REQUIRE(ensemble::run_ensemble(o).not_static == 1);
  const std::string r0 = ensemble::realisation_dir(out, 0);
  REQUIRE(fs::exists(r0 + "/checkpoint.h5"));  // kept for --max-time
  using Kind = ensemble::RealisationStatus::Kind;
  auto s = ensemble::ensemble_status(out);
  CHECK(s.rows[0].kind == Kind::not_static);
  CHECK(s.rows[0].message.find("--max-time") != std::string::npos);
  // held by a process (this one's lock) with the state and the checkpoint there: being
  // continued, so running, from the checkpoint
  const int lock_fd = ::open((r0 + "/.lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  REQUIRE(lock_fd >= 0);
  REQUIRE(::flock(lock_fd, LOCK_EX | LOCK_NB) == 0);
  s = ensemble::ensemble_status(out);
  CHECK(s.rows[0].kind == Kind::running);
  CHECK(s.rows[0].has_checkpoint);
  CHECK(s.rows[0].time == ensemble::read_checkpoint(r0 + "/checkpoint.h5").dynamic.time);
  ::close(lock_fd);
  CHECK(ensemble::ensemble_status(out).rows[0].kind == Kind::not_static);
  CHECK(ensemble::ensemble_status(out).rows[0].static_energy.empty());  // the experiment's
  // carried on under the translational test from the limit (the first check point at
  // t >= 5): said in the row, the table and the JSON
  const double limit = ensemble::read_checkpoint(r0 + "/checkpoint.h5").dynamic.time;
  char since[64];
  std::snprintf(since, sizeof since, "translational kinetic energy test since t = %.2f", limit);
  o.max_time = test::tiny_box()["stop"]["max_time"].get<double>();
  o.stop_energy = "translational";
  REQUIRE(ensemble::run_ensemble(o).done == 1);
  s = ensemble::ensemble_status(out);
  CHECK(s.rows[0].kind == Kind::static_state);
  CHECK(s.rows[0].static_energy == "translational");
  CHECK(s.rows[0].static_energy_since == limit);
  CHECK(ensemble::format_status(s).find(since) != std::string::npos);
  CHECK(ensemble::to_json(s)["per_realisation"][0]["energy"] == "translational");
}
