#include "apps/cli.hpp"

#include <cmath>
#include <csignal>
#include <stdexcept>

namespace forceline::apps {

double parse_number(const std::string& option, const std::string& value) {
  std::size_t used = 0;
  double x = 0;
  try {
    x = std::stod(value, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (value.empty() || used != value.size() || !std::isfinite(x))
    throw std::invalid_argument(option + ": expected a number, got '" + value + "'");
  return x;
}

std::int64_t parse_integer(const std::string& option, const std::string& value, std::int64_t lo,
                           std::int64_t hi) {
  const double x = parse_number(option, value);
  if (x != std::floor(x) || std::fabs(x) > 9e15)
    throw std::invalid_argument(option + ": expected an integer, got '" + value + "'");
  const auto i = static_cast<std::int64_t>(x);
  if (i < lo || i > hi)
    throw std::invalid_argument(option + ": " + value + " is out of range (" + std::to_string(lo) +
                                " to " + std::to_string(hi) + ")");
  return i;
}

const std::string& ArgCursor::value() {
  if (next_ >= args_.size()) throw std::invalid_argument("option " + arg() + " needs a value");
  return args_[next_++];
}

std::int64_t ArgCursor::integer(std::int64_t lo, std::int64_t hi) {
  const std::string& name = arg();
  const std::string& text = value();
  const std::int64_t i = parse_integer(name, text, std::numeric_limits<std::int64_t>::min(),
                                       std::numeric_limits<std::int64_t>::max());
  if (i < lo || i > hi)
    throw std::invalid_argument(
        name +
        (i < lo ? " must be >= " + std::to_string(lo) : " must be <= " + std::to_string(hi)) +
        " (got '" + text + "')");
  return i;
}

void ArgCursor::single(std::string& slot, const std::string& what) const {
  if (!slot.empty())
    throw std::invalid_argument("more than one " + what + " given ('" + slot + "' and '" + arg() +
                                "')");
  slot = arg();
}

void ArgCursor::unknown() const {
  throw std::invalid_argument("unknown option '" + arg() + "' (see forceline " + verb_ +
                              " --help)");
}

std::invalid_argument ArgCursor::missing(const std::string& what) const {
  return std::invalid_argument("missing " + what + " (see forceline " + verb_ + " --help)");
}

namespace {
std::atomic<bool> g_stop{false};
volatile std::sig_atomic_t g_signal = 0;
extern "C" void on_signal(int sig) {
  g_signal = sig;
  g_stop.store(true);
}
}  // namespace

bool run_option(ArgCursor& c, ensemble::EnsembleOptions& o) {
  if (c.is("--out")) {
    o.out = c.value();
  } else if (c.is("--realisations")) {
    o.realisations = c.integer(1);
  } else if (c.is("--threads")) {
    o.threads = static_cast<int>(c.integer(1));
  } else if (c.is("--max-time")) {
    o.max_time = c.number();
  } else if (c.is("--stop-energy")) {
    o.stop_energy = c.value();
  } else {
    return false;
  }
  return true;
}

std::atomic<bool>* install_interrupt_handler() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;  // a second signal terminates at once
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  std::signal(SIGXFSZ, SIG_IGN);
  return &g_stop;
}

int interrupt_signal() {
  return static_cast<int>(g_signal);
}

}  // namespace forceline::apps
