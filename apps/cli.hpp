#pragma once
// Pieces every verb of the command line shares: strict number parsing of option values,
// and the SIGINT/SIGTERM handler that asks long runs to checkpoint and stop.
#include <atomic>
#include <cstdint>
#include <limits>
#include <string>

namespace forceline::apps {

// The whole of `value` as a finite number (or a whole number within [lo, hi]), else
// std::invalid_argument naming the option and the text: "--threads: expected an integer,
// got '2x'", never std::stod's bare "stod" or a silent wrap-around.
double parse_number(const std::string& option, const std::string& value);
std::int64_t parse_integer(const std::string& option, const std::string& value,
                           std::int64_t lo = std::numeric_limits<std::int32_t>::min(),
                           std::int64_t hi = std::numeric_limits<std::int32_t>::max());

// Installs the handler (a second signal terminates at once) and returns the flag it sets;
// interrupt_signal() is the signal that arrived, 0 if none. SIGXFSZ is ignored, so that past
// a file size limit (ulimit -f) a write fails with EFBIG and is reported like a full disk,
// the last checkpoint kept, instead of the process dying.
std::atomic<bool>* install_interrupt_handler();
int interrupt_signal();

}  // namespace forceline::apps
