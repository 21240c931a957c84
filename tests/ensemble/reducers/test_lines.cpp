// Line tracing on analytic binned fields: force lines (trace_line, trace_from_top) and the
// streamlines of a velocity field (flow.hpp). Bilinear interpolation reproduces a linear
// field exactly and RK4 integrates a straight line exactly, so most checks are to round-off.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>

#include "ensemble/reducers/fields.hpp"
#include "ensemble/reducers/flow.hpp"

using namespace forceline::ensemble::reducers;

namespace {
BinGrid grid(int nc, int nz) {
  BinGrid g;
  g.nc = nc;
  g.nz = nz;
  g.dc = g.dz = 2;
  return g;
}
// A field sampled at the bin centres, NaN where `inside` is false.
template <class F, class In>
void sample(const BinGrid& g, F f, In inside, std::vector<double>& vc, std::vector<double>& vz) {
  vc.assign(g.size(), std::numeric_limits<double>::quiet_NaN());
  vz = vc;
  for (int k = 0; k < g.nz; ++k)
    for (int i = 0; i < g.nc; ++i) {
      const double c = g.centre_c(i), z = g.centre_z(k);
      if (!inside(c, z)) continue;
      const auto b = static_cast<std::size_t>(k * g.nc + i);
      f(c, z, vc[b], vz[b]);
    }
}
}  // namespace

TEST_CASE("force lines below a sloping free surface run straight down to the base") {
  // packing where z < 20 - c (a 45 degree surface), uniform direction (0.3, -1): the lines
  // lean towards the low side but gain depth below the surface, so each must reach the base
  // (interpolating between the bins that have data next to the empty ones above)
  const BinGrid g = grid(10, 10);
  std::vector<double> vc, vz, count;
  sample(
      g, [](double, double, double& a, double& b) { a = 0.3, b = -1; },
      [](double c, double z) { return z < 20 - c; }, vc, vz);
  for (double v : vc) count.push_back(std::isnan(v) ? 0.0 : 1.0);
  const auto lines = trace_from_top(g, count, vc, vz);
  REQUIRE(lines.size() == 9);  // column 9 (c = 19) holds no bin centre below the surface
  for (const auto& l : lines) {
    CAPTURE(l.front().first);
    REQUIRE(l.size() > 1);
    CHECK(l.back().second < g.z0 + 0.25);  // within one step of the base
    for (const auto& p : l)                // a straight line of slope dc/dz = -0.3 through the seed
      CHECK(std::fabs(p.first - l.front().first + 0.3 * (p.second - l.front().second)) < 1e-12);
  }
}

TEST_CASE("streamlines follow a uniform flow one per row and a rotation in circles") {
  SUBCASE("uniform horizontal flow: each row is one line across the grid") {
    const BinGrid g = grid(10, 5);
    std::vector<double> vc, vz;
    sample(
        g, [](double, double, double& a, double& b) { a = 1, b = 0; },
        [](double, double) { return true; }, vc, vz);
    const auto lines = streamlines(g, vc, vz, 1000);
    REQUIRE(lines.size() == 5);
    for (const auto& l : lines) {
      CHECK(l.front().first < 0.25);  // traced back to the inflow edge
      CHECK(l.back().first > 20 - 0.25);
      CHECK(l.front().first < l.back().first);  // oriented with the flow
      for (const auto& p : l) CHECK(p.second == l.front().second);
    }
  }
  SUBCASE("solid-body rotation about (10, 10): circles, upwards on one side") {
    const BinGrid g = grid(10, 10);
    std::vector<double> vc, vz;
    sample(
        g, [](double c, double z, double& a, double& b) { a = -(z - 10), b = c - 10; },
        [](double, double) { return true; }, vc, vz);
    const auto lines = streamlines(g, vc, vz, 400);
    REQUIRE(!lines.empty());
    // inside the hull of the bin centres (1 .. 19) the field is linear, so its bilinear
    // interpolation is exact (outside it is clamped to the outermost centres); on a circle of
    // radius r, an RK4 step of angle t = h / r scales the radius by 1 - t^6 / 144 + O(t^8)
    int inside = 0;
    bool up = false;
    for (const auto& l : lines) {
      bool in = true;
      for (const auto& p : l)
        in = in && p.first > 1 && p.first < 19 && p.second > 1 && p.second < 19;
      if (!in) continue;
      ++inside;
      const double r0 = std::hypot(l.front().first - 10, l.front().second - 10);
      const double per_step = r0 * std::pow(0.25 / r0, 6) / 144;
      for (std::size_t q = 0; q < l.size(); ++q) {
        // twice the leading term, plus round-off
        CHECK(std::fabs(std::hypot(l[q].first - 10, l[q].second - 10) - r0) <
              2 * per_step * static_cast<double>(l.size()) + 1e-12);
        if (q > 0) up = up || l[q].second > l[q - 1].second;
      }
    }
    CHECK(inside > 0);
    CHECK(up);  // a velocity is followed as it is, not turned downwards like a force line
  }
}
