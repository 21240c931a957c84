// The LAMMPS contact line has one writer and, beside it, one reader
// (interop/lammps_contact_line.hpp): a law written as `pair_style gran/...` or `fix
// wall/gran ...` reads back as the same ContactParams, bit for bit; and a model config
// without kt holds the law that LAMMPS' NULL gives.
#include <doctest/doctest.h>

#include <bit>
#include <cstdint>
#include <initializer_list>
#include <string>

#include "ensemble/model_config.hpp"
#include "interop/lammps_contact_line.hpp"
#include "interop/lammps_script.hpp"

using namespace forceline;

namespace {

std::uint64_t bits(double v) {
  return std::bit_cast<std::uint64_t>(v);
}

// Every field, doubles by their bits.
bool same(const core::ContactParams& a, const core::ContactParams& b) {
  return a.law == b.law && bits(a.kn) == bits(b.kn) && bits(a.kt) == bits(b.kt) &&
         bits(a.gamma_n) == bits(b.gamma_n) && bits(a.gamma_t) == bits(b.gamma_t) &&
         bits(a.mu) == bits(b.mu) && a.rescale_history == b.rescale_history;
}

core::ContactParams from_script(const std::string& text) {
  const auto s = interop::parse_lammps_script(text, "t.in");
  REQUIRE(s.pair);
  return interop::contact_params(*s.pair);
}

core::ContactParams from_config(const std::string& contact) {
  const auto j = nlohmann::json::parse("{" + contact + R"("box": {"lo": [0,0,0], "hi": [9,9,9]}})");
  io::JsonReader r(j, "model.json");
  const auto c = ensemble::read_simulation_config(r);
  r.finish();
  return c.contact;
}

}  // namespace

TEST_CASE("a contact law written for LAMMPS reads back the same, bit for bit") {
  for (auto law : {core::ContactLaw::hooke, core::ContactLaw::hertz})
    for (double kn : {2e5, 1e5 / 3})
      for (bool null_kt : {true, false})
        for (double gamma_t : {0.0, 25.0, 1.0 / 3})  // 0: no tangential damping (dampflag 0)
          for (double mu : {0.5, 0.1 / 3}) {
            core::ContactParams p;
            p.law = law;
            p.kn = kn;
            p.kt = null_kt ? core::default_kt(kn) : kn / 3.7;
            p.gamma_n = 100.0 / 3;
            p.gamma_t = gamma_t;
            p.mu = mu;
            CAPTURE(interop::gran_pair_lines(p));
            CHECK(same(from_script(interop::gran_pair_lines(p)), p));
            // a wall's line: its own friction, the rest the pair's
            const auto s = interop::parse_lammps_script(
                "fix w all wall/gran " + interop::gran_model_words(p, 0.3) + " zplane 0 NULL\n",
                "w.in");
            REQUIRE(s.walls.size() == 1);
            core::ContactParams wall = p;
            wall.mu = 0.3;
            CHECK(same(interop::contact_params(s.walls[0].params), wall));
          }
  // the words themselves: 17 digits, dampflag 0 without tangential damping
  CHECK(interop::gran_pair_lines(core::ContactParams{}) ==
        "pair_style gran/hooke/history 200000 57142.857142857145 50 0 0.5 0\npair_coeff * *\n");
}

TEST_CASE("a model config without kt is LAMMPS' NULL") {
  CHECK(same(from_config(R"("contact": {"law": "hooke", "kn": 2e5, "gamma_n": 50, "mu": 0.5},)"),
             from_script("pair_style gran/hooke/history 2e5 NULL 50 NULL 0.5 0\n")));
  CHECK(same(from_config(R"("contact": {"law": "hertz", "kn": 20000.0, "gamma_n": 50},)"),
             from_script("pair_style gran/hertz/history 20000 NULL 50 NULL 0.5 0\n")));
  // no contact object at all: ContactParams{}, Silbert's law in LAMMPS' words
  CHECK(same(from_config(""), core::ContactParams{}));
  CHECK(
      same(from_config(""), from_script("pair_style gran/hooke/history 2e5 NULL 50 NULL 0.5 0\n")));
}
