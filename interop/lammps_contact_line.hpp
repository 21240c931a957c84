#pragma once
// The contact law in LAMMPS' words: `pair_style gran/<model> Kn Kt gamma_n gamma_t xmu
// dampflag` and the same six numbers after `fix ID group wall/gran <model>`. One writer for
// every LAMMPS input forceline makes (the export of a state, the runs against `lmp` in the
// tests, dem_bench), and beside it the reader of the same words in an imported script, so
// that what is written reads back as the same ContactParams, bit for bit.
#include <cstddef>
#include <string>

#include "core/contact_model.hpp"
#include "interop/lammps_command.hpp"

namespace forceline::interop {

// The Hooke/Hertz parameters of gran/* pair styles and fix wall/gran (NULLs resolved as
// LAMMPS does: kt = core::default_kt(kn), gamma_t = gamma_n / 2, and gamma_t = 0 when
// dampflag is 0).
struct LammpsGranParams {
  std::string model;  // hooke, hooke/history, hertz/history
  double kn = 0, kt = 0, gamma_n = 0, gamma_t = 0, mu = 0;
  int dampflag = 0;
};

// "hooke/history Kn Kt gamma_n gamma_t xmu dampflag" (hertz/history for the Hertz law) with
// the friction `mu` (a wall has its own): every number to 17 significant digits, which
// LAMMPS reads back exactly; dampflag 1 where gamma_t is not 0.
std::string gran_model_words(const core::ContactParams& m, double mu);

// "pair_style gran/<model words>\npair_coeff * *\n": the particle-particle law.
std::string gran_pair_lines(const core::ContactParams& m);

// Whether `model` is a gran/* model that can be read (hooke, hooke/history, hertz/history).
bool is_gran_model(const std::string& model);

// Reads Kn Kt gamma_n gamma_t xmu dampflag from word k of c on; throws naming the file and
// line of a word it cannot read.
LammpsGranParams read_gran_params(const std::string& file, const LammpsCommand& c, std::size_t k,
                                  const std::string& model);

// The law those parameters give forceline: Hertz for hertz/history, Hooke otherwise, with
// the history projected without rescaling as gran/* does. (gran/hooke, without history, has
// no tangential spring in LAMMPS: its kt is ignored there.)
core::ContactParams contact_params(const LammpsGranParams& g);

}  // namespace forceline::interop
