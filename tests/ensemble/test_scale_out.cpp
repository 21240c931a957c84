// Scale-out (issue 10): an ensemble run in shards, in one folder or several, merged back
// (`forceline merge`, `forceline analyse DIR...`) equals the unsharded run bitwise: every
// state, the summary's sums and means, every dataset of the analysis. Folders of different
// experiments, thread counts or content are refused by name. `forceline slurm` writes a
// job array and an afterok merge job; the scripts are run once by hand (as SLURM would run
// them) and once on a real one-node SLURM cluster (scripts/slurm_local.sh), which skips
// with a visible message where SLURM cannot start, unless FORCELINE_REQUIRE_SLURM=1.
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <regex>
#include <sstream>
#include <thread>

#include "ensemble/ensemble_runner.hpp"
#include "ensemble_support.hpp"
#include "io/hdf5_file.hpp"

using namespace forceline;
namespace fs = std::filesystem;

namespace {

constexpr int kN = 4;  // realisations

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

std::string state_of(const std::string& dir, std::int64_t k) {
  return ensemble::realisation_dir(dir, k) + "/state.h5";
}

// `forceline ARGS...`: exit status, with stdout and stderr in *output.
int run_cli(const std::vector<std::string>& args, std::string* output = nullptr) {
  static int calls = 0;
  const std::string log =
      fs::path(FORCELINE_BINARY_DIR) / "test_scratch" /
      ("scale_out_" + std::to_string(getpid()) + "_" + std::to_string(calls++) + ".log");
  const int rc = test::wait_exit(test::spawn(args, log));
  if (output) *output = test::read_text(log);
  fs::remove(log);
  return rc;
}

// Runs shard K/N (1/1: the whole ensemble) of the tiny box into `out`, one at a time.
void run_shard(const std::string& experiment, const std::string& out, int shard, int shards) {
  auto o = test::ensemble_options(experiment, out, kN, 1);
  o.shard = shard;
  o.shards = shards;
  const auto rep = ensemble::run_ensemble(o);
  REQUIRE(rep.ok());
  REQUIRE(rep.done + rep.skipped == static_cast<int>(rep.outcomes.size()));
}

struct ScratchOwner {
  std::string path;
  ~ScratchOwner() {
    std::error_code ec;
    if (!path.empty()) fs::remove_all(path, ec);
  }
};

// The reference: the unsharded ensemble and its analysis (DIR/analysis.h5), once per
// process (ctest runs each test case in its own process).
struct Reference {
  std::string base, experiment, dir;
};
const Reference& reference() {
  static ScratchOwner owner;
  static const Reference ref = [] {
    Reference r;
    r.base = test::scratch("scale_out_" + std::to_string(getpid()));
    owner.path = r.base;
    r.experiment = test::write_json(r.base + "/tiny_box.json", test::tiny_box());
    r.dir = r.base + "/unsharded";
    run_shard(r.experiment, r.dir, 1, 1);
    std::string out;
    INFO(out);
    REQUIRE(run_cli({"analyse", r.dir}, &out) == 0);
    return r;
  }();
  return ref;
}

void check_same_states(const std::string& a, const std::string& b) {
  for (int k = 0; k < kN; ++k) test::check_same_state(state_of(a, k), state_of(b, k));
}

template <class T>
void check_same_dataset(const io::h5::File& a, const io::h5::File& b, const std::string& group,
                        const std::string& name) {
  INFO(group << "/" << name);
  const auto x = a.root().group(group).read<T>(name, 0);
  const auto y = b.root().group(group).read<T>(name, 0);
  CHECK(!x.empty());
  CHECK(test::same_bits(x, y));  // memcmp: NaN where no data compares equal to NaN
}

// Every dataset the analysis writes, bitwise; and the whole file with h5diff where
// hdf5-tools is installed (datasets and attributes, lines and CSV sources included).
void check_same_analysis(const std::string& a, const std::string& b) {
  INFO("comparing " << a << " with " << b);
  const auto fa = io::h5::File::open(a), fb = io::h5::File::open(b);
  CHECK(fa.root().integer_attribute("states") == kN);
  CHECK(fb.root().integer_attribute("states") == kN);
  for (const char* name :
       {"force_line_c", "force_line_z", "force_line_count", "rw_line_c", "rw_line_z", "sigma_cc",
        "sigma_cz", "sigma_zz", "fabric_cc", "fabric_cz", "fabric_zz", "coordination"})
    check_same_dataset<double>(fa, fb, "fields", name);
  check_same_dataset<double>(fa, fb, "drift", "u");
  check_same_dataset<std::int64_t>(fa, fb, "drift", "steps");
  check_same_dataset<double>(fa, fb, "drift", "u_profile");
  for (const char* name : {"depth", "var_x", "var_y"})
    check_same_dataset<double>(fa, fb, "diffusivity", name);
  for (const char* name : {"dem_error", "residual_fraction", "walk_conservation"})
    check_same_dataset<double>(fa, fb, "balance", name);
  for (const char* g : {"base_sigma_zz", "base_sigma_xz", "base_sigma_zz_rw", "wall_shear",
                        "wall_shear_rw", "mean_sigma_zz"})
    check_same_dataset<double>(fa, fb, g, "value");
  for (const char* g : {"base_sigma_zz", "wall_shear"})
    check_same_dataset<double>(fa, fb, g, "stderr");
  for (const char* attr : {"D_x", "D_y"}) {
    const double x = fa.root().group("diffusivity").number_attribute(attr);
    const double y = fb.root().group("diffusivity").number_attribute(attr);
    CHECK(std::memcmp(&x, &y, sizeof x) == 0);
  }
  if (std::system("command -v h5diff >/dev/null 2>&1") != 0) {
    MESSAGE("h5diff not found (hdf5-tools): whole-file comparison skipped");
    return;
  }
  const std::string cmd = "h5diff -q '" + a + "' '" + b + "' >/dev/null 2>&1";
  CHECK_MESSAGE(std::system(cmd.c_str()) == 0, cmd);
}

// The summary of a merged ensemble against the unsharded run's: the same counts, sums and
// means (computed over the states in index order, so bitwise) and the same row per
// realisation but for its wall time.
void check_same_summary(const std::string& merged, const std::string& unsharded) {
  auto m = nlohmann::json::parse(test::read_text(merged + "/summary.json"));
  auto u = nlohmann::json::parse(test::read_text(unsharded + "/summary.json"));
  for (const char* key : {"experiment", "realisations", "threads_per_realisation", "finished",
                          "static", "not_static", "failed", "interrupted", "steps", "mean"}) {
    INFO(key);
    CHECK(m[key] == u[key]);
  }
  REQUIRE(m["per_realisation"].size() == kN);
  for (int k = 0; k < kN; ++k) {
    auto a = m["per_realisation"][k], b = u["per_realisation"][k];
    CHECK(a["index"] == k);
    a.erase("wall_seconds");
    b.erase("wall_seconds");
    CHECK(a == b);
  }
  CHECK(m["missing"].empty());
  CHECK(m["shard"].is_null());
}

// A copy of an ensemble folder.
std::string copy_folder(const std::string& from, const std::string& to) {
  fs::remove_all(to);
  fs::copy(from, to, fs::copy_options::recursive);
  return to;
}

// ---- SLURM -------------------------------------------------------------------------------

bool slurm_required() {
  const char* e = std::getenv("FORCELINE_REQUIRE_SLURM");
  return e && std::string(e) == "1";
}

bool on_path(const std::string& program) {
  const std::string cmd = "PATH=$PATH:/usr/sbin:/sbin command -v " + program + " >/dev/null 2>&1";
  return std::system(cmd.c_str()) == 0;
}

// Why a local cluster cannot be started here, or "".
std::string slurm_unavailable() {
  for (const char* p : {"sbatch", "squeue", "scontrol", "sinfo", "slurmctld", "slurmd", "munged"})
    if (!on_path(p)) return std::string(p) + " not found (apt-get install slurm-wlm munge)";
  if (::geteuid() != 0) return "not root (slurmd must start jobs as their submitter)";
  return "";
}

// A one-node cluster in `dir` for the lifetime of the object (scripts/slurm_local.sh).
class LocalCluster {
 public:
  explicit LocalCluster(std::string dir) : dir_(std::move(dir)) {
    const std::string log = dir_ + ".log";
    // the script's watcher stops the daemons should this process be killed
    const std::string cmd = "SLURM_LOCAL_OWNER=" + std::to_string(getpid()) + " bash '" + script() +
                            "' start '" + dir_ + "' >'" + log + "' 2>&1";
    const auto t0 = std::chrono::steady_clock::now();
    started_ = std::system(cmd.c_str()) == 0;
    seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    output_ = test::read_text(log);
    if (started_) ::setenv("SLURM_CONF", (dir_ + "/slurm.conf").c_str(), 1);
  }
  ~LocalCluster() {
    const std::string cmd = "bash '" + script() + "' stop '" + dir_ + "' >/dev/null 2>&1";
    if (std::system(cmd.c_str()) != 0) std::fprintf(stderr, "slurm_local.sh stop failed\n");
  }
  LocalCluster(const LocalCluster&) = delete;
  LocalCluster& operator=(const LocalCluster&) = delete;
  bool started() const { return started_; }
  double seconds() const { return seconds_; }
  const std::string& output() const { return output_; }
  std::string log(const std::string& daemon) const {
    return test::read_text(dir_ + "/log/" + daemon + ".log");
  }

 private:
  static std::string script() {
    return std::string(FORCELINE_SOURCE_DIR) + "/scripts/slurm_local.sh";
  }
  std::string dir_, output_;
  bool started_ = false;
  double seconds_ = 0;
};

// JobState of a job (COMPLETED, FAILED, PENDING, ...; "" when scontrol no longer knows it).
std::string job_state(const std::string& id) {
  const std::string cmd = "scontrol show job -o " + id + " 2>/dev/null";
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return "";
  std::string out;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  ::pclose(p);
  std::smatch m;
  return std::regex_search(out, m, std::regex(R"(JobState=(\S+))")) ? m[1].str() : "";
}

}  // namespace

TEST_CASE("merge: shards run into separate folders merge to the unsharded run bitwise") {
  const auto& ref = reference();
  const std::string base = test::scratch("scale_out_merge");
  const std::string a = base + "/shard1", b = base + "/shard2", merged = base + "/merged";
  run_shard(ref.experiment, a, 1, 2);
  run_shard(ref.experiment, b, 2, 2);
  CHECK(fs::exists(a + "/summary_shard_1_of_2.json"));
  CHECK(!fs::exists(state_of(a, 1)));  // shard 1 of 2 holds realisations 0 and 2

  std::string out;
  REQUIRE_MESSAGE(run_cli({"merge", a, b, "--out", merged}, &out) == 0, out);
  CHECK(contains(out, "4 of 4 realisations (4 added)"));
  check_same_states(ref.dir, merged);
  check_same_summary(merged, ref.dir);
  CHECK(nlohmann::json::parse(test::read_text(merged + "/summary.json"))["merged_from"].size() ==
        2);
  CHECK(nlohmann::json::parse(test::read_text(merged + "/experiment.json")) == test::tiny_box());

  REQUIRE_MESSAGE(run_cli({"analyse", merged}, &out) == 0, out);
  check_same_analysis(ref.dir + "/analysis.h5", merged + "/analysis.h5");
  // analyse over the shard folders directly, given in the opposite order
  REQUIRE_MESSAGE(run_cli({"analyse", b, a, "--out", base + "/direct.h5"}, &out) == 0, out);
  check_same_analysis(ref.dir + "/analysis.h5", base + "/direct.h5");
  // one shard alone: an analysis of 2 states, and a note that the others are missing
  REQUIRE(run_cli({"analyse", a}, &out) == 0);
  CHECK(contains(out, "2 of the ensemble's 4 realisations have no state yet"));

  // merging again into the merged folder adds nothing and changes no result
  REQUIRE_MESSAGE(run_cli({"merge", a, b, "--out", merged}, &out) == 0, out);
  CHECK(contains(out, "(0 added)"));
  check_same_summary(merged, ref.dir);
  // a realisation missing from every folder: exit 3, listed, counted in the summary
  REQUIRE(run_cli({"merge", a, "--out", base + "/half"}, &out) == 3);
  CHECK(contains(out, "realisations without a state: 1 3"));
  const auto half = nlohmann::json::parse(test::read_text(base + "/half/summary.json"));
  CHECK(half["finished"] == 2);
  CHECK(half["missing"] == nlohmann::json::array({1, 3}));
}

TEST_CASE("merge and analyse refuse other experiments, thread counts and differing content") {
  const auto& ref = reference();
  const std::string base = test::scratch("scale_out_refuse");
  const std::string a = base + "/shard1", b = base + "/shard2";
  run_shard(ref.experiment, a, 1, 2);
  run_shard(ref.experiment, b, 2, 2);
  std::string out;

  // another seed: another ensemble
  auto other = test::tiny_box();
  other["seed"] = 6;
  const std::string other_dir = base + "/seed6";
  run_shard(test::write_json(base + "/seed6.json", other), other_dir, 2, 2);
  CHECK(run_cli({"merge", a, other_dir, "--out", base + "/m1"}, &out) == 1);
  CHECK(contains(out, other_dir + "/experiment.json differs from " + a +
                          "/experiment.json at /seed (replace)"));
  CHECK(contains(out, "same experiment and seed"));
  CHECK(!fs::exists(base + "/m1/summary.json"));
  CHECK(run_cli({"analyse", a, other_dir, "--out", base + "/x.h5"}, &out) == 1);
  CHECK(contains(out, "/seed (replace)"));

  // another thread count per realisation (as ensemble.json records it)
  const std::string threads = copy_folder(b, base + "/threads2");
  auto meta = nlohmann::json::parse(test::read_text(threads + "/ensemble.json"));
  meta["threads_per_realisation"] = 2;
  test::write_json(threads + "/ensemble.json", meta);
  CHECK(run_cli({"merge", a, threads, "--out", base + "/m2"}, &out) == 1);
  CHECK(contains(out, "run with 2 threads per realisation and " + a + " with 1"));

  // the same realisation with other content (one coordinate one ulp away)
  const std::string edited = copy_folder(a, base + "/edited");
  {
    auto s = ensemble::read_state(state_of(edited, 2));
    s.particles.x[3] = std::nextafter(s.particles.x[3], 1e9);
    ensemble::write_state(state_of(edited, 2), s);
  }
  CHECK(run_cli({"merge", a, b, edited, "--out", base + "/m3"}, &out) == 1);
  CHECK(contains(out, "realisation 2 differs between " + state_of(a, 2) + " and " +
                          state_of(edited, 2) + " (first at particles/x)"));
  CHECK(run_cli({"analyse", edited, a, "--out", base + "/y.h5"}, &out) == 1);
  CHECK(contains(out, "realisation 2 differs between"));

  // a copy with the same content (another run's wall times) is a duplicate, not a conflict
  const std::string copy = copy_folder(a, base + "/copy");
  {
    auto s = ensemble::read_state(state_of(copy, 0));
    s.record.wall_seconds += 1.0;
    ensemble::write_state(state_of(copy, 0), s);
  }
  REQUIRE_MESSAGE(run_cli({"merge", a, copy, b, "--out", base + "/m4"}, &out) == 0, out);
  check_same_states(ref.dir, base + "/m4");

  // several folders need --out; a foreign non-empty folder is not merged into
  CHECK(run_cli({"merge", a, b}, &out) == 1);
  CHECK(contains(out, "--out DIR_MERGED"));
  fs::create_directories(base + "/foreign");
  std::ofstream(base + "/foreign/notes.txt") << "mine\n";
  CHECK(run_cli({"merge", a, b, "--out", base + "/foreign"}, &out) == 1);
  CHECK(contains(out, "is not an ensemble folder"));
}

TEST_CASE("two shards started at once into one folder, merged in place: the unsharded run") {
  const auto& ref = reference();
  const std::string base = test::scratch("scale_out_shared");
  const std::string dir = base + "/shared";
  // both processes find the folder empty: experiment.json is created once, ensemble.json
  // under its lock, each shard writes its own summary
  std::vector<pid_t> pids;
  for (const char* shard : {"1/2", "2/2"})
    pids.push_back(test::spawn({"run", ref.experiment, "--out", dir, "--realisations",
                                std::to_string(kN), "--threads", "1", "--shard", shard, "--log"},
                               base + "/run.log"));
  for (const pid_t p : pids) CHECK(test::wait_exit(p) == 0);
  INFO(test::read_text(base + "/run.log"));
  CHECK(fs::exists(dir + "/summary_shard_1_of_2.json"));
  CHECK(fs::exists(dir + "/summary_shard_2_of_2.json"));
  CHECK(nlohmann::json::parse(test::read_text(dir + "/ensemble.json"))["realisations"] == kN);
  for (const auto& f : fs::directory_iterator(dir))  // no temporary file left behind
    CHECK_MESSAGE(f.path().filename().string().find(".new.") == std::string::npos,
                  f.path().string());
  std::string out;
  REQUIRE_MESSAGE(run_cli({"merge", dir}, &out) == 0, out);
  CHECK(contains(out, "(0 added)"));
  check_same_states(ref.dir, dir);
  check_same_summary(dir, ref.dir);
  CHECK(nlohmann::json::parse(test::read_text(dir + "/summary.json"))["shard_summaries"].size() ==
        2);
}

TEST_CASE("forceline slurm: a job array of shards and an afterok merge job, run by hand") {
  const auto& ref = reference();
  const std::string base = test::scratch("scale_out_scripts");
  const std::string dir = base + "/ens";
  std::string out;
  REQUIRE_MESSAGE(run_cli({"slurm", ref.experiment, "--shards", "2", "--realisations",
                           std::to_string(kN), "--out", dir, "--cpus-per-task", "1", "--time",
                           "00:10:00", "--partition", "debug", "--account", "proj42",
                           // the experiment's own limit and test: passed on, the bits unchanged
                           "--max-time", "60", "--stop-energy", "total"},
                          &out) == 0,
                  out);
  CHECK(contains(out, "4 realisations in 2 shards"));
  REQUIRE(test::tiny_box()["stop"]["max_time"] == 60);
  // the folder is an ensemble folder before any job runs
  CHECK(nlohmann::json::parse(test::read_text(dir + "/experiment.json")) == test::tiny_box());
  CHECK(nlohmann::json::parse(test::read_text(dir + "/ensemble.json"))["realisations"] == kN);
  const std::string array = test::read_text(dir + "/slurm/run_shards.sbatch");
  const std::string merge = test::read_text(dir + "/slurm/merge.sbatch");
  const std::string submit = test::read_text(dir + "/slurm/submit.sh");
  INFO(array << merge << submit);
  for (const char* line : {"#SBATCH --array=1-2\n", "#SBATCH --cpus-per-task=1\n",
                           "#SBATCH --time=00:10:00\n", "#SBATCH --partition=debug\n",
                           "#SBATCH --account=proj42\n", "--shard \"${SLURM_ARRAY_TASK_ID}/2\"",
                           "threads=${SLURM_CPUS_PER_TASK:-1}", "export OMP_NUM_THREADS=$threads",
                           "--realisations 4", " --max-time 60 --stop-energy total --log\n"})
    CHECK_MESSAGE(contains(array, line), line);
  CHECK(contains(merge, "merge '" + dir + "'\n"));
  CHECK(contains(merge, "analyse '" + dir + "'\n"));
  CHECK(contains(merge, "#SBATCH --partition=debug\n"));
  CHECK(contains(submit, "--dependency=afterok:\"$array\""));
  CHECK((fs::status(dir + "/slurm/submit.sh").permissions() & fs::perms::owner_exec) !=
        fs::perms::none);

  // run the scripts as SLURM would: each array task with its environment, then the merge
  for (const char* task : {"2", "1"}) {
    const std::string cmd = "cd '" + base + "' && SLURM_ARRAY_TASK_ID=" + task +
                            " SLURM_CPUS_PER_TASK=1 bash '" + dir +
                            "/slurm/run_shards.sbatch' >>'" + base + "/tasks.log' 2>&1";
    CHECK_MESSAGE(std::system(cmd.c_str()) == 0, test::read_text(base + "/tasks.log"));
  }
  const std::string cmd = "cd '" + base + "' && SLURM_CPUS_PER_TASK=1 bash '" + dir +
                          "/slurm/merge.sbatch' >>'" + base + "/tasks.log' 2>&1";
  REQUIRE_MESSAGE(std::system(cmd.c_str()) == 0, test::read_text(base + "/tasks.log"));
  check_same_states(ref.dir, dir);
  check_same_summary(dir, ref.dir);
  check_same_analysis(ref.dir + "/analysis.h5", dir + "/analysis.h5");

  // refused before anything is queued
  CHECK(run_cli({"slurm", ref.experiment, "--shards", "5", "--realisations", "4", "--out",
                 base + "/e2"},
                &out) == 1);
  CHECK(contains(out, "--shards 5 exceeds the 4 realisations"));
  CHECK(run_cli({"slurm", ref.experiment, "--shards", "2", "--out", base + "/e3", "--time", "1h"},
                &out) == 1);
  CHECK(contains(out, "--time: expected [D-]HH:MM:SS"));
  CHECK(run_cli(
            {"slurm", ref.experiment, "--shards", "2", "--out", base + "/e4", "--partition", "a b"},
            &out) == 1);
  CHECK(contains(out, "--partition: 'a b' is not a SLURM name"));
  CHECK(run_cli({"slurm", ref.experiment, "--shards", "2", "--out", base + "/e5", "--stop-energy",
                 "spin"},
                &out) == 1);
  CHECK(contains(out, "--stop-energy must be total or translational, not 'spin'"));
  CHECK(
      run_cli({"slurm", ref.experiment, "--shards", "2", "--out", base + "/e6", "--max-time", "-5"},
              &out) == 1);
  CHECK(contains(out, "--max-time must be a positive number"));
  for (const char* e : {"/e5", "/e6"}) CHECK_FALSE(fs::exists(base + e));
  auto other = test::tiny_box();
  other["seed"] = 6;
  CHECK(run_cli(
            {"slurm", test::write_json(base + "/seed6.json", other), "--shards", "2", "--out", dir},
            &out) == 1);
  CHECK(contains(out, "holds a different experiment"));
}

TEST_CASE(
    "on a one-node SLURM cluster: the job array and the merge job give the unsharded "
    "analysis bitwise") {
  const std::string why = slurm_unavailable();
  if (!why.empty()) {
    if (slurm_required()) FAIL("SLURM unavailable but FORCELINE_REQUIRE_SLURM=1: " << why);
    MESSAGE("SKIPPED: " << why);
    return;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const auto& ref = reference();
  const std::string base = test::scratch("scale_out_slurm");
  // the cluster's folder must be private to root (munge checks); not under the build tree's
  // permissions
  std::string cluster_dir = (fs::temp_directory_path() / "forceline-slurm-XXXXXX").string();
  REQUIRE(::mkdtemp(cluster_dir.data()) != nullptr);
  struct Remove {
    std::string path;
    ~Remove() {
      std::error_code ec;
      fs::remove_all(path, ec);
    }
  } remove{cluster_dir};
  LocalCluster cluster(cluster_dir + "/cluster");
  if (!cluster.started()) {
    if (slurm_required())
      FAIL("scripts/slurm_local.sh could not start a cluster (FORCELINE_REQUIRE_SLURM=1):\n"
           << cluster.output());
    MESSAGE("SKIPPED: scripts/slurm_local.sh could not start a cluster here:\n"
            << cluster.output());
    return;
  }
  MESSAGE("local cluster up in " << cluster.seconds() << " s");
  const std::string dir = base + "/ens";
  std::string out;
  const auto t_submit = std::chrono::steady_clock::now();
  REQUIRE_MESSAGE(run_cli({"slurm", ref.experiment, "--shards", "2", "--realisations",
                           std::to_string(kN), "--out", dir, "--cpus-per-task", "1", "--time",
                           "00:05:00", "--merge-time", "00:05:00", "--submit"},
                          &out) == 0,
                  out);
  std::smatch m;
  REQUIRE_MESSAGE(std::regex_search(out, m, std::regex(R"(array_job=(\d+)\s+merge_job=(\d+))")),
                  out);
  const std::string array = m[1].str(), merge = m[2].str();
  // wait for the merge job (it starts once both array tasks have succeeded)
  std::string state;
  const auto deadline = t_submit + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    state = job_state(merge);
    if (state == "COMPLETED" || state == "FAILED" || state == "CANCELLED" || state == "TIMEOUT" ||
        state == "NODE_FAIL")
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_submit).count();
  std::string logs;
  for (const auto& f : fs::directory_iterator(dir + "/slurm"))
    if (f.path().extension() == ".out")
      logs += "---- " + f.path().string() + "\n" + test::read_text(f.path().string());
  INFO("array task states: " << job_state(array + "_1") << " " << job_state(array + "_2"));
  INFO(logs);
  INFO("---- slurmctld.log (end)\n"
       << [&] {
            const std::string l = cluster.log("slurmctld");
            return l.size() > 3000 ? l.substr(l.size() - 3000) : l;
          }());
  REQUIRE(state == "COMPLETED");
  CHECK(job_state(array + "_1") == "COMPLETED");
  CHECK(job_state(array + "_2") == "COMPLETED");
  CHECK(fs::exists(dir + "/summary_shard_1_of_2.json"));
  CHECK(fs::exists(dir + "/summary_shard_2_of_2.json"));
  check_same_states(ref.dir, dir);
  check_same_summary(dir, ref.dir);
  check_same_analysis(ref.dir + "/analysis.h5", dir + "/analysis.h5");
  MESSAGE("submit to merged analysis "
          << waited << " s; whole test "
          << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() << " s");
}
