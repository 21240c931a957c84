#pragma once
// The progress of an ensemble run as it goes: one line per running realisation under a
// header (a terminal, redrawn in place), or log lines (a file: a line at every start and
// end and one per realisation every `log_interval` s).
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <map>
#include <mutex>
#include <string>

namespace forceline::ensemble {

using Clock = std::chrono::steady_clock;

inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Safe to call from every worker thread at once.
class ProgressDisplay {
 public:
  ProgressDisplay(std::FILE* f, bool tty, double log_interval, std::string name, std::size_t todo,
                  std::size_t skipped, int concurrent);

  // a realisation's start, end (`ended`, after `wall` seconds) or failure
  void event(std::int64_t k, const std::string& text, bool ended = false, double wall = 0);
  // a line about the whole ensemble
  void note(const std::string& text);
  // a running realisation's status line
  void update(std::int64_t k, const std::string& line);
  void finish();

 private:
  struct Running {
    std::string line;
    Clock::time_point last_log{};
  };

  std::string header() const;
  void log(const std::string& s);
  void emit(const std::string& s);
  void erase();
  void draw(bool force);

  std::mutex m_;
  std::FILE* f_;
  bool tty_;
  double log_interval_;
  std::string name_;
  std::size_t todo_, skipped_;
  int concurrent_;
  std::size_t ended_ = 0;
  double wall_sum_ = 0;
  std::map<std::int64_t, Running> running_;
  int drawn_ = 0;
  Clock::time_point last_draw_{};
};

}  // namespace forceline::ensemble
