// forceline analyse: the reducers over the static states of an ensemble folder.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "apps/cli.hpp"
#include "apps/verbs.hpp"
#include "ensemble/ensemble_merge.hpp"
#include "ensemble/reducers/analysis.hpp"

namespace forceline::apps {

namespace {
const char* kHelp = R"(usage: forceline analyse DIR [DIR...] [--out FILE.h5] [--bin B] [--walks N]
                         [--seed S] [--walk-force total|normal] [--line-force normal|total]
                         [--allow-not-static] [--no-flow] [--dense F]

Reads DIR/experiment.json and every DIR/realisation_*/state.h5 (one at a time, in
realisation order), and writes FILE.h5 (default DIR/analysis.h5; with several folders
--out is needed) with force lines, random-walk lines, coarse-grained
stress, fabric, coordination, drift u and diffusivity D, boundary tractions from the DEM
and from the random walks with ensemble standard errors, and the weight balances; plus
FILE_*.csv profiles in the layout `forceline closure --compare` reads. Piles also get the
cubic drift fit of eq. 2.7b (s = r / R_z from the ensemble's free surface).

Where realisations have deposition snapshots (DIR/realisation_*/snapshot_*.h5, the
experiment's "snapshots"), it also writes group /flow: per snapshot time the binned mean
velocity, the displacement to the next snapshot, solid fraction, release time, and
streamlines and force lines where the solid fraction is at least F (--dense, 0.35).
--no-flow skips them. Options are recorded in the output (docs/FORMATS.md).
Several folders (shards of one ensemble, as `forceline merge` takes them) are analysed as
one ensemble: the same experiment and threads per realisation are required, and a
realisation present in several folders must be bitwise the same in each.
)";
}  // namespace

int verb_analyse(const Args& args) {
  std::vector<std::string> dirs;
  std::string out;
  ensemble::reducers::AnalysisOptions opt;
  ArgCursor c(args, "analyse");
  while (c.next()) {
    auto force = [&](const std::string& v) {
      if (v == "total") return ensemble::reducers::ForceChoice::total;
      if (v == "normal") return ensemble::reducers::ForceChoice::normal;
      throw std::invalid_argument(c.arg() + ": expected 'total' or 'normal', got '" + v + "'");
    };
    if (c.help()) {
      std::fputs(kHelp, stdout);
      return 0;
    } else if (c.is("--out")) {
      out = c.value();
    } else if (c.is("--bin")) {
      opt.bin = c.number();
      if (!(opt.bin > 0)) throw std::invalid_argument("--bin must be > 0");
    } else if (c.is("--walks")) {
      opt.walks_per_start = static_cast<int>(c.integer(2));  // the diffusivity needs a spread
    } else if (c.is("--seed")) {
      opt.seed = static_cast<std::uint64_t>(c.integer(0, kMaxSeed));
    } else if (c.is("--walk-force")) {
      opt.network.walk_force = force(c.value());
    } else if (c.is("--line-force")) {
      opt.network.line_force = force(c.value());
    } else if (c.is("--allow-not-static")) {
      opt.allow_not_static = true;
    } else if (c.is("--no-flow")) {
      opt.flow = false;
    } else if (c.is("--dense")) {
      opt.dense = c.number();
      if (!(opt.dense > 0 && opt.dense < 1))
        throw std::invalid_argument("--dense must be in (0, 1)");
    } else if (c.positional()) {
      dirs.push_back(c.arg());
    } else {
      c.unknown();
    }
  }
  if (dirs.empty()) throw c.missing("DIR");
  if (out.empty() && dirs.size() > 1)
    throw std::invalid_argument("several folders: say where the analysis goes with --out FILE.h5");
  const auto g = ensemble::gather_states(dirs);
  const auto& e = g.experiment;
  if (g.states.empty())
    throw std::runtime_error(dirs.front() +
                             ": no realisation_*/state.h5 (run forceline run first)");
  if (out.empty()) out = (std::filesystem::path(dirs.front()) / "analysis.h5").string();
  const auto r = ensemble::reducers::analyse_states(e, g.states, opt);
  ensemble::reducers::write_analysis(out, r, opt);
  double worst_balance = 0, worst_walk = 0, resid = 0;
  for (std::size_t k = 0; k < r.states.size(); ++k) {
    worst_balance = std::max(worst_balance, std::fabs(r.balance_error[k]));
    worst_walk = std::max(worst_walk, std::fabs(r.walk_conservation[k]));
    resid = std::max(resid, r.residual_fraction[k]);
  }
  std::printf("analysed %zu static states of %s\n", r.states.size(), e.name.c_str());
  if (static_cast<std::int64_t>(g.states.size()) < g.realisations)
    std::printf("note: %lld of the ensemble's %lld realisations have no state yet\n",
                static_cast<long long>(g.realisations - static_cast<std::int64_t>(g.states.size())),
                static_cast<long long>(g.realisations));
  std::printf(
      "DEM weight balance (boundary - sum m a_z = weight): worst relative error %.2e; "
      "max |sum m a_z| / weight %.2e\n",
      worst_balance, resid);
  std::printf("random-walk weight conservation: worst relative error %.2e\n", worst_walk);
  std::printf("diffusivity D_x = %.3f d_p (fit over depth %.1f..%.1f)\n", r.diffusivity.D_x,
              r.diffusivity.fit_lo, r.diffusivity.fit_hi);
  std::size_t snapshot_times = 0;
  for (const auto& f : r.flow.snapshots) snapshot_times += f.states > 0 ? 1 : 0;
  if (snapshot_times > 0)
    std::printf("deposition flow: %zu snapshot times (group /flow)\n", snapshot_times);
  std::printf("wrote %s (+ CSV profiles)\n", out.c_str());
  return 0;
}

}  // namespace forceline::apps
