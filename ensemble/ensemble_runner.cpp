#include "ensemble/ensemble_runner.hpp"

#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <thread>

#include "ensemble/checkpoint_file.hpp"
#include "ensemble/progress_display.hpp"
#include "ensemble/run_realisation.hpp"
#include "ensemble/state_file.hpp"
#include "io/atomic_write.hpp"
#include "io/json_reader.hpp"

namespace forceline::ensemble {

namespace fs = std::filesystem;

std::vector<std::int64_t> shard_realisations(std::int64_t n, int shard, int shards) {
  if (shards < 1 || shard < 1 || shard > shards)
    throw std::invalid_argument("shard " + std::to_string(shard) + "/" + std::to_string(shards) +
                                ": expected K/N with 1 <= K <= N");
  std::vector<std::int64_t> ks;
  for (std::int64_t k = shard - 1; k < n; k += shards) ks.push_back(k);
  return ks;
}

void adopt_experiment_copy(const std::string& dir, const Experiment& e, const std::string& source) {
  const fs::path copy = fs::path(dir) / "experiment.json";
  fs::create_directories(dir);
  if (!fs::exists(copy)) create_text_exclusively(copy, e.source.dump(1) + "\n");
  const nlohmann::json held = io::load_json_file(copy.string());
  if (held != e.source)
    throw std::invalid_argument(
        dir + " holds a different experiment (" + copy.string() + " differs from " + source +
        " at " + io::json_difference(held, e.source) + "); use another --out folder");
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
  if (fs::exists(meta)) ensemble_meta = io::load_json_file(meta.string());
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
  io::write_text_atomically(
      meta.string(),
      nlohmann::json(
          {{"realisations", n},
           {"threads_per_realisation", threads_per},
           {"seed_rule", "realisation k uses realisation_seed(seed, k) (docs/FORMATS.md)"}})
              .dump(1) +
          "\n");
  return {std::move(e), n};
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
  io::write_text_atomically(rep.summary_path, s.dump(1) + "\n");
  return rep;
}

namespace {

// The realisations ks still to run, as indices into ks (and outcomes); the others' outcomes
// are set: skipped where finished (its folder tidied), failed where its state is unreadable
// or another's. One stopped short of a time limit raised since is still to run.
std::vector<std::int64_t> sort_out_finished(const EnsembleOptions& o, const Experiment& e,
                                            const std::vector<std::int64_t>& ks,
                                            std::vector<RealisationOutcome>& outcomes) {
  std::vector<std::int64_t> todo;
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
        throw io::h5::Error(state + ": belongs to another experiment or realisation");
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
  return todo;
}

void count_outcomes(EnsembleReport& rep, const std::vector<RealisationOutcome>& outcomes) {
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
}

}  // namespace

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
  std::vector<RealisationOutcome> outcomes(ks.size());
  const std::vector<std::int64_t> todo = sort_out_finished(o, e, ks, outcomes);
  const int total = o.threads > 0 ? o.threads : omp_get_max_threads();
  const int concurrent =
      std::max(1, std::min<int>(total / std::max(1, threads_per),
                                static_cast<int>(std::max<std::size_t>(1, todo.size()))));
  const bool tty =
      o.progress_mode < 0 ? (o.progress && isatty(fileno(o.progress))) : o.progress_mode == 1;
  ProgressDisplay display(o.progress ? o.progress : stderr, tty, o.log_interval, e.name,
                          todo.size(), ks.size() - todo.size(), concurrent);
  if (o.realisations > 0 && n > o.realisations)
    display.note(o.out + " already holds " + std::to_string(n) + " realisations (" +
                 (out / "ensemble.json").string() + "); an ensemble never shrinks, so all " +
                 std::to_string(n) + " are run, not --realisations " +
                 std::to_string(o.realisations));
  for (const auto& oc : outcomes)
    if (oc.status == RealisationOutcome::Status::failed)
      display.event(oc.index, "FAILED: " + oc.message);
  const RealisationContext cx{e, o, display};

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
        oc = run_realisation(cx, oc.index);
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

  count_outcomes(rep, outcomes);
  const std::string name = o.shards > 1 ? "summary_shard_" + std::to_string(o.shard) + "_of_" +
                                              std::to_string(o.shards) + ".json"
                                        : "summary.json";
  rep.summary_path = (out / name).string();
  io::write_text_atomically(
      rep.summary_path,
      ensemble_summary(e, o.out, n, o.shard, o.shards, outcomes, seconds_since(t0)).dump(1) + "\n");
  rep.outcomes = std::move(outcomes);
  return rep;
}

}  // namespace forceline::ensemble
