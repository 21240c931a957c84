// Times a 1000 (lateral) x 1000 (depth) closure solve for the paper's funnel pile (moving
// free surface, axisymmetric, eq. 2.7a) and bumpy silo (walls, eq. 2.8a). Best of 5 runs.
#include <algorithm>
#include <chrono>
#include <cstdio>

#include "closure/solver.hpp"

using namespace forceline::closure;

namespace {

double time_solve(const Problem& p, Solution& s) {
  double best = 1e30;
  for (int rep = 0; rep < 5; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    s = solve(p);
    best = std::min(best,
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return best;
}

}  // namespace

int main() {
  struct Case {
    const char* name;
    Problem p;
  };
  Case cases[3];
  cases[0].name = "funnel pile (axisymmetric cone, preset eq. 2.7a)";
  cases[0].p.geometry = Geometry::cone_pile(Coordinates::axisymmetric, 90, 19.9);
  cases[0].p.drift = Field::preset("funnel_pile");
  cases[1].name = "bumpy silo (Cartesian, alpha = 0, preset eq. 2.8a)";
  cases[1].p.geometry = Geometry::silo(Coordinates::cartesian, 10, 260, 0.0);
  cases[1].p.drift = Field::preset("bumpy_silo");
  cases[2].name = "funnel pile, drift as a parsed expression";
  cases[2].p.geometry = Geometry::cone_pile(Coordinates::axisymmetric, 90, 19.9);
  cases[2].p.drift = Field::expression("0.28 * (r / R)^0.29");
  for (Case& c : cases) {
    c.p.lateral_cells = 1000;
    c.p.depth_steps = 1000;
    c.p.rho_g = 1.1459156;
    Solution s;
    const double t = time_solve(c.p, s);
    std::printf("closure_bench: %-52s 1000 x 1000: %.3f s (best of 5), balance error %.1e\n",
                c.name, t, s.balance_error());
  }
  return 0;
}
