#pragma once
// Pieces every verb of the command line shares: strict number parsing of option values,
// and the SIGINT/SIGTERM handler that asks long runs to checkpoint and stop.
#include <atomic>
#include <string>

namespace forceline::apps {

// The whole of `value` as a number (or an integer), else std::invalid_argument naming the
// option: "--threads: expected an integer, got '2x'".
double parse_number(const std::string& option, const std::string& value);
long long parse_integer(const std::string& option, const std::string& value);

// Installs the handler (a second signal terminates at once) and returns the flag it sets;
// interrupt_signal() is the signal that arrived, 0 if none.
std::atomic<bool>* install_interrupt_handler();
int interrupt_signal();

}  // namespace forceline::apps
