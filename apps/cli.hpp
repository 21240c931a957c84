#pragma once
// Pieces every verb of the command line shares: the walk over its arguments with strict
// number parsing of option values and one wording of every error, and the SIGINT/SIGTERM
// handler that asks long runs to checkpoint and stop.
#include <atomic>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>

#include "apps/verbs.hpp"
#include "ensemble/ensemble_runner.hpp"

namespace forceline::apps {

// The whole of `value` as a finite number (or a whole number within [lo, hi]), else
// std::invalid_argument naming the option and the text: "--threads: expected an integer,
// got '2x'", never std::stod's bare "stod" or a silent wrap-around.
double parse_number(const std::string& option, const std::string& value);
std::int64_t parse_integer(const std::string& option, const std::string& value,
                           std::int64_t lo = std::numeric_limits<std::int32_t>::min(),
                           std::int64_t hi = std::numeric_limits<std::int32_t>::max());

// The largest seed an option takes (parse_integer holds whole numbers to 9e15 anyway).
inline constexpr std::int64_t kMaxSeed = std::numeric_limits<std::int64_t>::max();

// A verb's arguments, one at a time, with the errors every verb words alike:
//   for (ArgCursor c(args, "run"); c.next();)
//     if (c.help()) { ...; return 0; }
//     else if (c.is("--out")) o.out = c.value();
//     else if (c.is("--threads")) o.threads = static_cast<int>(c.integer(1));
//     else if (c.positional()) c.single(o.experiment, "EXPERIMENT.json");
//     else c.unknown();
class ArgCursor {
 public:
  ArgCursor(const Args& args, std::string verb) : args_(args), verb_(std::move(verb)) {}

  // Moves to the next argument; false past the last.
  bool next() {
    if (next_ >= args_.size()) return false;
    cur_ = next_++;
    return true;
  }
  const std::string& arg() const { return args_[cur_]; }
  bool is(std::string_view name) const { return arg() == name; }
  bool help() const { return is("--help") || is("-h"); }
  bool positional() const { return arg().empty() || arg().front() != '-'; }

  // The current option's value (the argument after it): "option --out needs a value".
  const std::string& value();
  // The value as a finite number, or as a whole number in [lo, hi] ("--threads must be
  // >= 1" below lo): parse_number / parse_integer's errors otherwise.
  double number() { return parse_number(arg(), value()); }
  std::int64_t integer(std::int64_t lo = std::numeric_limits<std::int32_t>::min(),
                       std::int64_t hi = std::numeric_limits<std::int32_t>::max());
  // The argument after the current one if `accept` takes it (consumed), else nullptr: for
  // an option followed by a variable number of values.
  template <class Accept>
  const std::string* take_if(Accept accept) {
    if (next_ >= args_.size() || !accept(args_[next_])) return nullptr;
    return &args_[next_++];
  }
  // The current (positional) argument into `slot`, which must still be empty: "more than
  // one EXPERIMENT.json given ('b.json')".
  void single(std::string& slot, const std::string& what) const;
  // "unknown option '--x' (see forceline VERB --help)"
  [[noreturn]] void unknown() const;
  // "missing WHAT (see forceline VERB --help)", to throw after the walk
  std::invalid_argument missing(const std::string& what) const;

 private:
  const Args& args_;
  std::string verb_;
  std::size_t cur_ = 0, next_ = 0;
};

// The options `forceline run` and `forceline pipeline` share, into `o`: --out DIR,
// --realisations N, --threads T, --max-time T and --stop-energy E (the last two checked by
// the runner). False where the cursor's argument is none of them.
bool run_option(ArgCursor& c, ensemble::EnsembleOptions& o);

// Installs the handler (a second signal terminates at once) and returns the flag it sets;
// interrupt_signal() is the signal that arrived, 0 if none. SIGXFSZ is ignored, so that past
// a file size limit (ulimit -f) a write fails with EFBIG and is reported like a full disk,
// the last checkpoint kept, instead of the process dying.
std::atomic<bool>* install_interrupt_handler();
int interrupt_signal();

}  // namespace forceline::apps
