#include "interop/lammps_command.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace forceline::interop {

std::string exact_number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

void fail_at(const std::string& file, int line, const std::string& what) {
  throw std::runtime_error(file + ":" + std::to_string(line) + ": " + what);
}

double number_word(const std::string& file, const LammpsCommand& c, std::size_t k,
                   const char* what) {
  if (k >= c.words.size()) fail_at(file, c.line, std::string("missing ") + what);
  const std::string& w = c.words[k];
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(w, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != w.size() || !std::isfinite(v))
    fail_at(file, c.line, std::string("expected a number for ") + what + ", got '" + w + "'");
  return v;
}

}  // namespace forceline::interop
