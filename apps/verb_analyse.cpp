// forceline analyse: the reducers over the static states of an ensemble folder.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "apps/options.hpp"
#include "apps/verbs.hpp"
#include "ensemble/reducers/analysis.hpp"

namespace forceline::apps {

namespace {
const char* kHelp = R"(usage: forceline analyse DIR [--out FILE.h5] [--bin B] [--walks N] [--seed S]
                         [--walk-force total|normal] [--line-force normal|total]
                         [--allow-not-static]

Reads DIR/experiment.json and every DIR/realisation_*/state.h5 (one at a time), and writes
FILE.h5 (default DIR/analysis.h5) with force lines, random-walk lines, coarse-grained
stress, fabric, coordination, drift u and diffusivity D, boundary tractions from the DEM
and from the random walks with ensemble standard errors, and the weight balances; plus
FILE_*.csv profiles in the layout `forceline closure --compare` reads.
Options are recorded in the output (docs/FORMATS.md).
)";
}  // namespace

int verb_analyse(const Args& args) {
  std::string dir, out;
  ensemble::reducers::AnalysisOptions opt;
  for (std::size_t a = 0; a < args.size(); ++a) {
    auto value = [&]() -> const std::string& {
      if (a + 1 >= args.size()) throw std::invalid_argument("option " + args[a] + " needs a value");
      return args[++a];
    };
    const std::string& s = args[a];
    auto force = [&](const std::string& v) {
      if (v == "total") return ensemble::reducers::ForceChoice::total;
      if (v == "normal") return ensemble::reducers::ForceChoice::normal;
      throw std::invalid_argument(s + ": expected 'total' or 'normal', got '" + v + "'");
    };
    if (s == "--help" || s == "-h") {
      std::fputs(kHelp, stdout);
      return 0;
    } else if (s == "--out") {
      out = value();
    } else if (s == "--bin") {
      opt.bin = option_number(s, value());
      if (!(opt.bin > 0)) throw std::invalid_argument("--bin must be > 0");
    } else if (s == "--walks") {
      opt.walks_per_start = static_cast<int>(option_integer(s, value()));
      if (opt.walks_per_start < 2)
        throw std::invalid_argument("--walks must be >= 2 (the diffusivity needs a spread)");
    } else if (s == "--seed") {
      opt.seed = static_cast<std::uint64_t>(
          option_integer(s, value(), 0, std::numeric_limits<std::int64_t>::max()));
    } else if (s == "--walk-force") {
      opt.network.walk_force = force(value());
    } else if (s == "--line-force") {
      opt.network.line_force = force(value());
    } else if (s == "--allow-not-static") {
      opt.allow_not_static = true;
    } else if (!s.empty() && s[0] == '-') {
      throw std::invalid_argument("unknown option " + s + " (see forceline analyse --help)");
    } else if (dir.empty()) {
      dir = s;
    } else {
      throw std::invalid_argument("unexpected argument " + s);
    }
  }
  if (dir.empty()) throw std::invalid_argument("missing DIR (see forceline analyse --help)");
  namespace fs = std::filesystem;
  const std::string exp_path = (fs::path(dir) / "experiment.json").string();
  if (!fs::exists(exp_path))
    throw std::runtime_error(exp_path + ": not found (is " + dir +
                             " an ensemble folder written by forceline run?)");
  const auto e = ensemble::read_experiment(exp_path);
  std::vector<std::string> states;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const auto name = entry.path().filename().string();
    if (!entry.is_directory() || name.rfind("realisation_", 0) != 0) continue;
    const auto st = entry.path() / "state.h5";
    if (fs::exists(st)) states.push_back(st.string());
  }
  std::sort(states.begin(), states.end());
  if (states.empty())
    throw std::runtime_error(dir + ": no realisation_*/state.h5 (run forceline run first)");
  if (out.empty()) out = (fs::path(dir) / "analysis.h5").string();
  const auto r = ensemble::reducers::analyse_states(e, states, opt);
  ensemble::reducers::write_analysis(out, r, opt);
  double worst_balance = 0, worst_walk = 0, resid = 0;
  for (std::size_t k = 0; k < r.states.size(); ++k) {
    worst_balance = std::max(worst_balance, std::fabs(r.balance_error[k]));
    worst_walk = std::max(worst_walk, std::fabs(r.walk_conservation[k]));
    resid = std::max(resid, r.residual_fraction[k]);
  }
  std::printf("analysed %zu static states of %s\n", r.states.size(), e.name.c_str());
  std::printf(
      "DEM weight balance (boundary - sum m a_z = weight): worst relative error %.2e; "
      "max |sum m a_z| / weight %.2e\n",
      worst_balance, resid);
  std::printf("random-walk weight conservation: worst relative error %.2e\n", worst_walk);
  std::printf("diffusivity D_x = %.3f d_p (fit over depth %.1f..%.1f)\n", r.diffusivity.D_x,
              r.diffusivity.fit_lo, r.diffusivity.fit_hi);
  std::printf("wrote %s (+ CSV profiles)\n", out.c_str());
  return 0;
}

}  // namespace forceline::apps
