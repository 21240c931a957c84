#pragma once
// Wall-clock time per phase of a step, printed at the end of a run as LAMMPS does.
#include <array>
#include <chrono>
#include <cstdio>
#include <string>

namespace forceline::core {

enum class Phase { neighbor, pair, walls, integrate, other, count };

class PhaseTimers {
 public:
  using clock = std::chrono::steady_clock;
  void add(Phase p, clock::duration d) { t_[static_cast<int>(p)] += d; }
  double seconds(Phase p) const {
    return std::chrono::duration<double>(t_[static_cast<int>(p)]).count();
  }
  double total() const {
    double s = 0;
    for (int p = 0; p < static_cast<int>(Phase::count); ++p) s += seconds(static_cast<Phase>(p));
    return s;
  }
  void reset() { t_.fill({}); }
  static const char* name(Phase p) {
    static const char* names[] = {"Neigh", "Pair", "Walls", "Integrate", "Other"};
    return names[static_cast<int>(p)];
  }
  // LAMMPS-like breakdown table.
  std::string table() const {
    std::string s = "Section   |  time (s)  | %total\n----------+------------+-------\n";
    const double tot = total();
    char line[96];
    for (int p = 0; p < static_cast<int>(Phase::count); ++p) {
      const double v = seconds(static_cast<Phase>(p));
      std::snprintf(line, sizeof line, "%-9s | %10.4f | %5.1f\n", name(static_cast<Phase>(p)), v,
                    tot > 0 ? 100 * v / tot : 0.0);
      s += line;
    }
    return s;
  }

 private:
  std::array<clock::duration, static_cast<int>(Phase::count)> t_{};
};

// Adds the time of its scope to one phase.
class ScopedPhase {
 public:
  ScopedPhase(PhaseTimers& t, Phase p) : t_(t), p_(p), start_(PhaseTimers::clock::now()) {}
  ~ScopedPhase() { t_.add(p_, PhaseTimers::clock::now() - start_); }
  ScopedPhase(const ScopedPhase&) = delete;
  ScopedPhase& operator=(const ScopedPhase&) = delete;

 private:
  PhaseTimers& t_;
  Phase p_;
  PhaseTimers::clock::time_point start_;
};

}  // namespace forceline::core
