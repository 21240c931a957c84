#include "interop/lammps_contact_line.hpp"

namespace forceline::interop {

std::string gran_model_words(const core::ContactParams& m, double mu) {
  const int dampflag = m.gamma_t != 0.0 ? 1 : 0;
  return std::string(m.law == core::ContactLaw::hertz ? "hertz" : "hooke") + "/history " +
         exact_number(m.kn) + " " + exact_number(m.kt) + " " + exact_number(m.gamma_n) + " " +
         exact_number(m.gamma_t) + " " + exact_number(mu) + " " + std::to_string(dampflag);
}

std::string gran_pair_lines(const core::ContactParams& m) {
  return "pair_style gran/" + gran_model_words(m, m.mu) + "\npair_coeff * *\n";
}

bool is_gran_model(const std::string& m) {
  return m == "hooke" || m == "hooke/history" || m == "hertz/history";
}

LammpsGranParams read_gran_params(const std::string& file, const LammpsCommand& c, std::size_t k,
                                  const std::string& model) {
  LammpsGranParams p;
  p.model = model;
  p.kn = number_word(file, c, k, "Kn");
  p.kt = k + 1 < c.words.size() && c.words[k + 1] == "NULL" ? core::default_kt(p.kn)
                                                            : number_word(file, c, k + 1, "Kt");
  p.gamma_n = number_word(file, c, k + 2, "gamma_n");
  p.gamma_t = k + 3 < c.words.size() && c.words[k + 3] == "NULL"
                  ? 0.5 * p.gamma_n
                  : number_word(file, c, k + 3, "gamma_t");
  p.mu = number_word(file, c, k + 4, "xmu");
  const double d = number_word(file, c, k + 5, "dampflag");
  if (d != 0 && d != 1) fail_at(file, c.line, "dampflag must be 0 or 1");
  p.dampflag = static_cast<int>(d);
  if (p.dampflag == 0) p.gamma_t = 0;
  return p;
}

core::ContactParams contact_params(const LammpsGranParams& g) {
  core::ContactParams p;
  p.law = g.model == "hertz/history" ? core::ContactLaw::hertz : core::ContactLaw::hooke;
  p.kn = g.kn;
  p.kt = g.kt;
  p.gamma_n = g.gamma_n;
  p.gamma_t = g.gamma_t;
  p.mu = g.mu;
  p.rescale_history = false;
  return p;
}

}  // namespace forceline::interop
