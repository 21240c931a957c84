#include "ensemble/ensemble_report.hpp"

#include <cmath>
#include <filesystem>

#include "ensemble/realisation_folder.hpp"
#include "ensemble/state_file.hpp"

namespace forceline::ensemble {

namespace fs = std::filesystem;

namespace {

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

}  // namespace

// The summary is built from the state files on disk, so it covers realisations finished by
// earlier runs as well.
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

std::vector<RealisationOutcome> outcomes_on_disk(
    const std::string& dir, std::int64_t n, const std::map<std::int64_t, std::string>& failures,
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

}  // namespace forceline::ensemble
