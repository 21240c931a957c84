#include "ensemble/progress_display.hpp"

#include <cmath>
#include <ctime>
#include <limits>
#include <sstream>

namespace forceline::ensemble {

namespace {

std::string hms(double s) {
  if (!std::isfinite(s) || s < 0) return "--";
  const long v = std::lround(s);
  char b[32];
  if (v >= 3600)
    std::snprintf(b, sizeof b, "%ldh%02ldm", v / 3600, (v / 60) % 60);
  else if (v >= 60)
    std::snprintf(b, sizeof b, "%ldm%02lds", v / 60, v % 60);
  else
    std::snprintf(b, sizeof b, "%lds", v);
  return b;
}

}  // namespace

ProgressDisplay::ProgressDisplay(std::FILE* f, bool tty, double log_interval, std::string name,
                                 std::size_t todo, std::size_t skipped, int concurrent)
    : f_(f),
      tty_(tty),
      log_interval_(log_interval),
      name_(std::move(name)),
      todo_(todo),
      skipped_(skipped),
      concurrent_(concurrent) {}

void ProgressDisplay::event(std::int64_t k, const std::string& text, bool ended, double wall) {
  std::lock_guard<std::mutex> g(m_);
  if (ended) {
    running_.erase(k);
    ++ended_;
    wall_sum_ += wall;
  }
  emit("realisation " + std::to_string(k) + ": " + text);
  draw(true);
}

void ProgressDisplay::note(const std::string& text) {
  std::lock_guard<std::mutex> g(m_);
  emit(text);
}

void ProgressDisplay::update(std::int64_t k, const std::string& line) {
  std::lock_guard<std::mutex> g(m_);
  auto& r = running_[k];
  r.line = line;
  const auto now = Clock::now();
  if (tty_) {
    draw(false);
  } else if (r.last_log == Clock::time_point{} ||
             std::chrono::duration<double>(now - r.last_log).count() >= log_interval_) {
    r.last_log = now;
    log(line + " | " + header());
  }
}

void ProgressDisplay::finish() {
  std::lock_guard<std::mutex> g(m_);
  if (tty_) erase();
}

std::string ProgressDisplay::header() const {
  std::ostringstream s;
  const double eta = ended_ > 0 ? wall_sum_ / static_cast<double>(ended_) *
                                      static_cast<double>(todo_ - ended_) / concurrent_
                                : std::numeric_limits<double>::quiet_NaN();
  s << name_ << ": " << ended_ << "/" << todo_ << " ended";
  if (skipped_) s << " (+" << skipped_ << " done earlier)";
  s << ", " << running_.size() << " running, ETA " << hms(eta);
  return s.str();
}

void ProgressDisplay::log(const std::string& s) {
  const auto t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char ts[32];
  std::strftime(ts, sizeof ts, "%H:%M:%S", std::localtime(&t));
  std::fprintf(f_, "[%s] %s\n", ts, s.c_str());
  std::fflush(f_);
}

void ProgressDisplay::emit(const std::string& s) {
  if (tty_) {
    erase();
    std::fprintf(f_, "%s\n", s.c_str());
  } else {
    log(s);
  }
}

void ProgressDisplay::erase() {
  if (drawn_ > 0) std::fprintf(f_, "\033[%dA\r\033[J", drawn_);
  drawn_ = 0;
}

void ProgressDisplay::draw(bool force) {
  if (!tty_) return;
  const auto now = Clock::now();
  if (!force && std::chrono::duration<double>(now - last_draw_).count() < 0.25) return;
  last_draw_ = now;
  erase();
  std::fprintf(f_, "%s\n", header().c_str());
  for (const auto& [k, r] : running_) std::fprintf(f_, "  %s\n", r.line.c_str());
  drawn_ = 1 + static_cast<int>(running_.size());
  std::fflush(f_);
}

}  // namespace forceline::ensemble
