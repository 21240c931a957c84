#include "apps/cli.hpp"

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
  if (used != value.size() || value.empty())
    throw std::invalid_argument(option + ": expected a number, got '" + value + "'");
  return x;
}

long long parse_integer(const std::string& option, const std::string& value) {
  const double x = parse_number(option, value);
  if (x != static_cast<double>(static_cast<long long>(x)))
    throw std::invalid_argument(option + ": expected an integer, got '" + value + "'");
  return static_cast<long long>(x);
}

namespace {
std::atomic<bool> g_stop{false};
volatile std::sig_atomic_t g_signal = 0;
extern "C" void on_signal(int sig) {
  g_signal = sig;
  g_stop.store(true);
}
}  // namespace

std::atomic<bool>* install_interrupt_handler() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;  // a second signal terminates at once
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  return &g_stop;
}

int interrupt_signal() { return static_cast<int>(g_signal); }

}  // namespace forceline::apps
