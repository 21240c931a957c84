#pragma once
// The test that ends a deposition: the packing has come to rest.
namespace forceline::core {

// The paper's static test (SPEC section 2), the defaults of every experiment's "stop" and of
// a LAMMPS import: kinetic energy per mobile grain below 1e-10 m_p g d_p for 1 time unit.
inline constexpr double kStaticThreshold = 1e-10;
inline constexpr double kStaticWindow = 1.0;

// The static state (SPEC section 2): kinetic energy per mobile particle below a threshold
// over a whole window after the last insertion.
class StaticStateDetector {
 public:
  StaticStateDetector(double threshold = kStaticThreshold, double window = kStaticWindow)
      : threshold_(threshold), window_(window) {}
  // Call with the time, the kinetic energy per mobile particle, and whether insertion is
  // finished; returns true once the criterion holds.
  bool update(double time, double ke_per_particle, bool insertion_done) {
    if (!insertion_done || !(ke_per_particle < threshold_)) {
      below_since_ = -1;
      return false;
    }
    if (below_since_ < 0) below_since_ = time;
    // less 1e-12: the clock accumulates dt, so a window of whole check intervals closes at
    // the check point that ends it rather than one later
    return time - below_since_ >= window_ - 1e-12;
  }
  double below_since() const { return below_since_; }
  void set_below_since(double t) { below_since_ = t; }
  double threshold() const { return threshold_; }
  double window() const { return window_; }

 private:
  double threshold_, window_;
  double below_since_ = -1;
};

}  // namespace forceline::core
