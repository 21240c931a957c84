#include "ensemble/ensemble_merge.hpp"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>

#include "ensemble/ensemble_runner.hpp"
#include "io/atomic_write.hpp"
#include "io/json_reader.hpp"

namespace forceline::ensemble {

namespace fs = std::filesystem;

namespace {

bool same_path(const std::string& a, const std::string& b) {
  std::error_code ec;
  return fs::equivalent(a, b, ec);
}

struct Bytes {
  const char* name;
  const void* data;
  std::size_t size;
};

std::vector<Bytes> field_bytes(const core::Particles& p) {
  std::vector<Bytes> v;
  p.for_each_field([&](const char* name, const auto& f, bool) {
    v.push_back({name, f.data(), f.size() * sizeof(f[0])});
  });
  return v;
}

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

// The failures that a folder's own summaries record, by realisation.
std::map<std::int64_t, std::string> reported_failures(const std::string& dir) {
  std::map<std::int64_t, std::string> failed;
  for (const auto& f : fs::directory_iterator(dir)) {
    const std::string name = f.path().filename().string();
    if (name.rfind("summary", 0) != 0 || f.path().extension() != ".json") continue;
    const nlohmann::json s = io::load_json_file(f.path().string());
    for (const auto& row : s.value("per_realisation", nlohmann::json::array()))
      if (row.value("status", std::string()) == "failed")
        failed[row.at("index").get<std::int64_t>()] =
            row.value("message", std::string("failed")) + " (" + f.path().string() + ")";
  }
  return failed;
}

// Puts the files of a finished realisation folder (state, sidecar, snapshots) into `to`:
// hard links, or copies where the file systems differ; the state last and atomically,
// since its presence is what marks the realisation finished.
void add_realisation(const fs::path& from, const fs::path& to) {
  fs::create_directories(to);
  auto put = [&](const fs::path& src) {
    const fs::path dst = to / src.filename();
    io::write_atomically(dst.string(), [&](const std::string& tmp) {
      std::error_code ec;
      fs::create_hard_link(src, tmp, ec);
      if (ec) fs::copy_file(src, tmp, fs::copy_options::overwrite_existing);
    });
  };
  for (const auto& f : fs::directory_iterator(from)) {
    const std::string name = f.path().filename().string();
    if (!f.is_regular_file() || name.empty() || name[0] == '.' || name == "state.h5" ||
        name.rfind("checkpoint.h5", 0) == 0)
      continue;  // locks, temporary files, checkpoints
    put(f.path());
  }
  put(from / "state.h5");
}

}  // namespace

std::string state_difference(const ParticleState& a, const ParticleState& b) {
  const Provenance &p = a.provenance, &q = b.provenance;
  if (p.experiment != q.experiment) return "experiment";
  if (p.seed != q.seed || p.realisation != q.realisation) return "realisation / seed";
  if (p.threads != q.threads) return "threads per realisation";
  if (a.kind != b.kind || a.step != b.step || !same_bits(a.time, b.time)) return "step / time";
  if (a.is_static != b.is_static) return "is_static";
  if (a.particles.size() != b.particles.size()) return "particle count";
  const auto fa = field_bytes(a.particles), fb = field_bytes(b.particles);
  for (std::size_t f = 0; f < fa.size(); ++f)
    if (fa[f].size != fb[f].size || std::memcmp(fa[f].data, fb[f].data, fa[f].size) != 0)
      return std::string("particles/") + fa[f].name;
  if (a.contacts.size() != b.contacts.size()) return "contact count";
  for (std::size_t k = 0; k < a.contacts.size(); ++k) {
    const core::Contact &c = a.contacts[k], &d = b.contacts[k];
    const double u[] = {c.nx, c.ny, c.nz, c.fnx, c.fny, c.fnz, c.ftx, c.fty, c.ftz, c.overlap};
    const double v[] = {d.nx, d.ny, d.nz, d.fnx, d.fny, d.fnz, d.ftx, d.fty, d.ftz, d.overlap};
    if (c.i != d.i || c.j != d.j || c.wall != d.wall || std::memcmp(u, v, sizeof u) != 0)
      return "contacts";
  }
  if (a.wall_forces.size() != b.wall_forces.size() ||
      (!a.wall_forces.empty() && std::memcmp(a.wall_forces.data(), b.wall_forces.data(),
                                             a.wall_forces.size() * sizeof(a.wall_forces[0]))))
    return "walls/force";
  return "";
}

GatheredStates gather_states(const std::vector<std::string>& dirs) {
  if (dirs.empty()) throw std::invalid_argument("no ensemble folder given");
  GatheredStates g;
  g.dirs = dirs;
  nlohmann::json reference;
  int threads = -1;
  std::string threads_dir;
  std::map<std::int64_t, std::vector<std::string>> found;  // k -> its state files
  for (const auto& dir : dirs) {
    const std::string exp = (fs::path(dir) / "experiment.json").string();
    if (!fs::exists(exp))
      throw std::runtime_error(exp + ": not found (is " + dir +
                               " an ensemble folder written by forceline run?)");
    const nlohmann::json j = io::load_json_file(exp);
    if (reference.is_null()) {
      reference = j;
      g.experiment = read_experiment(exp);
    } else if (j != reference) {
      throw std::invalid_argument(exp + " differs from " + dirs.front() + "/experiment.json at " +
                                  io::json_difference(reference, j) +
                                  ": the folders hold different ensembles (merging needs the "
                                  "same experiment and seed)");
    }
    const fs::path meta = fs::path(dir) / "ensemble.json";
    if (fs::exists(meta)) {
      const nlohmann::json m = io::load_json_file(meta.string());
      g.realisations = std::max(g.realisations, m.value("realisations", std::int64_t{0}));
      const int p = m.value("threads_per_realisation", -1);
      if (p > 0 && threads > 0 && p != threads)
        throw std::invalid_argument(
            dir + " was run with " + std::to_string(p) + " threads per realisation and " +
            threads_dir + " with " + std::to_string(threads) +
            ": their realisations are not the same (results are bitwise reproducible only for "
            "a fixed count)");
      if (p > 0 && threads < 0) {
        threads = p;
        threads_dir = dir;
      }
    }
    for (const auto& entry : fs::directory_iterator(dir)) {
      const std::int64_t k = realisation_index(entry.path().filename().string());
      const fs::path st = entry.path() / "state.h5";
      if (k >= 0 && entry.is_directory() && fs::exists(st)) found[k].push_back(st.string());
    }
  }
  if (threads < 0) threads = g.experiment.model.threads;
  g.experiment.model.threads = threads;
  for (const auto& [k, paths] : found) {
    const std::string& first = paths.front();
    const ParticleState h = read_state_header(first);
    if (h.provenance.experiment != reference || h.provenance.realisation != k)
      throw std::runtime_error(
          first + ": holds realisation " + std::to_string(h.provenance.realisation) +
          (h.provenance.experiment != reference ? " of another experiment"
                                                : ", not " + std::to_string(k)));
    if (h.provenance.threads != threads)
      throw std::runtime_error(first + ": written with " + std::to_string(h.provenance.threads) +
                               " threads per realisation, the ensemble with " +
                               std::to_string(threads));
    std::optional<ParticleState> full;
    for (std::size_t d = 1; d < paths.size(); ++d) {
      if (same_path(first, paths[d])) continue;
      if (!full) full = read_state(first);
      const std::string diff = state_difference(*full, read_state(paths[d]));
      if (!diff.empty())
        throw std::runtime_error("realisation " + std::to_string(k) + " differs between " + first +
                                 " and " + paths[d] + " (first at " + diff +
                                 "): the folders are not shards of one ensemble");
    }
    g.index.push_back(k);
    g.states.push_back(first);
    g.realisations = std::max(g.realisations, k + 1);
  }
  return g;
}

MergeReport merge_ensembles(const std::vector<std::string>& dirs, const std::string& out) {
  if (out.empty()) throw std::invalid_argument("missing --out DIR");
  std::vector<std::string> inputs = dirs;
  const bool out_is_input = std::any_of(dirs.begin(), dirs.end(),
                                        [&](const std::string& d) { return same_path(d, out); });
  if (!out_is_input && fs::exists(out)) {
    if (fs::exists(fs::path(out) / "experiment.json"))
      inputs.push_back(out);  // an earlier merge: what it holds is checked like the rest
    else if (!fs::is_empty(out))
      throw std::invalid_argument(out +
                                  " exists and is not an ensemble folder; merge into a new "
                                  "or empty folder");
  }
  MergeReport rep;
  rep.gathered = gather_states(inputs);
  const GatheredStates& g = rep.gathered;
  if (g.realisations < 1)
    throw std::runtime_error("no realisation and no ensemble.json in the folders to merge");

  // out becomes an ensemble folder of the same experiment, N and threads per realisation
  EnsembleOptions o;
  o.experiment = (fs::path(inputs.front()) / "experiment.json").string();
  o.out = out;
  o.realisations = g.realisations;
  o.threads_per_realisation = g.experiment.model.threads;
  const PreparedEnsemble prepared = prepare_ensemble(o);

  for (std::size_t q = 0; q < g.index.size(); ++q) {
    const fs::path from = fs::path(g.states[q]).parent_path();
    const fs::path to = realisation_dir(out, g.index[q]);
    if (same_path(from.string(), to.string())) continue;
    if (fs::exists(to / "state.h5")) continue;  // in an input folder, compared above
    add_realisation(from, to);
    ++rep.added;
  }

  // one summary from every state now in out; failures reported by the folders' summaries
  // for the realisations that no folder finished
  std::map<std::int64_t, std::string> failures;
  double longest = 0;
  nlohmann::json merged_from = nlohmann::json::array(), summaries = nlohmann::json::array();
  for (const auto& dir : inputs) {
    merged_from.push_back(fs::absolute(dir).lexically_normal().string());
    for (const auto& [k, m] : reported_failures(dir)) failures.emplace(k, m);
    for (const auto& f : fs::directory_iterator(dir)) {
      const std::string name = f.path().filename().string();
      if (name.rfind("summary_shard_", 0) != 0 || f.path().extension() != ".json") continue;
      const nlohmann::json s = io::load_json_file(f.path().string());
      longest = std::max(longest, s.value("run_wall_seconds", 0.0));
      summaries.push_back(fs::absolute(f.path()).lexically_normal().string());
    }
  }
  std::vector<RealisationOutcome> outcomes =
      outcomes_on_disk(out, g.realisations, failures, "no state.h5 in any merged folder");
  for (const auto& oc : outcomes)
    if (oc.status == RealisationOutcome::Status::failed ||
        oc.status == RealisationOutcome::Status::interrupted)
      rep.missing.push_back(oc.index);
  nlohmann::json s =
      ensemble_summary(prepared.experiment, out, g.realisations, 1, 1, outcomes, longest);
  s["shard"] = nullptr;
  s["merged_from"] = merged_from;
  s["shard_summaries"] = summaries;
  s["missing"] = rep.missing;
  s["run_wall_seconds_definition"] = "the longest run among the merged shard summaries";
  rep.summary_path = (fs::path(out) / "summary.json").string();
  io::write_text_atomically(rep.summary_path, s.dump(1) + "\n");
  return rep;
}

}  // namespace forceline::ensemble
