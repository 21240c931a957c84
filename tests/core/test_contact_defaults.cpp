// The contact law's defaults have one home, core::ContactParams{}; the tangential stiffness
// without a given kt is LAMMPS' NULL, computed in LAMMPS' order.
#include <doctest/doctest.h>

#include <bit>
#include <cstdint>
#include <initializer_list>

#include "core/contact_model.hpp"

using namespace forceline;

namespace {
std::uint64_t bits(double v) {
  return std::bit_cast<std::uint64_t>(v);
}
}  // namespace

TEST_CASE("the default kt is LAMMPS' kn * 2.0/7.0, bit for bit") {
  // LAMMPS' pair gran/*/history and fix wall/gran: `kt = kn * 2.0/7.0` for a NULL Kt
  for (double kn : {2e5, 2e4, 1e5, 1e6, 5e4, 3e5, 1.0, 7.0, 12345.678, 2.5e7})
    CHECK(bits(core::default_kt(kn)) == bits(kn * 2.0 / 7.0));
  // ... which is not 2/7 * kn: for Silbert's kn they differ in the last bit
  CHECK(bits(2e5 * 2.0 / 7.0) != bits(2.0 / 7.0 * 2e5));
  const core::ContactParams p{};
  CHECK(bits(p.kt) == bits(core::default_kt(p.kn)));
  CHECK(p.kn == 2e5);
}
