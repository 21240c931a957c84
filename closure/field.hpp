#pragma once
// A scalar field of (lateral coordinate, depth): the drift u (eqs. 2.7-2.9) or the
// diffusivity D. Built from a constant, a named preset, an expression or a table; chosen
// once, evaluated in the solver's loops through one indirect call.
#include <functional>
#include <memory>
#include <string>

#include "closure/expression.hpp"
#include "closure/table.hpp"

namespace forceline::closure {

class Field {
 public:
  // What the field was built from, so that it can be written back as JSON (closure/config.hpp).
  struct Source {
    enum class Kind { constant, expression, preset, table, function };
    Kind kind = Kind::constant;
    double value = 0;                    // constant
    std::string text;                    // the expression's text, or the preset's name
    std::shared_ptr<const Table> table;  // table
  };

  Field();  // the constant 0

  static Field constant(double value);
  static Field expression(const std::string& text);  // see expression.hpp
  static Field table(Table t);                       // validates t
  static Field preset(const std::string& name);      // see drift_presets.hpp
  static Field function(std::function<double(const Variables&)> f, std::string description);

  double operator()(const Variables& v) const { return f_(v); }
  bool is_constant() const { return is_constant_; }
  const std::string& description() const { return description_; }
  const Source& source() const { return source_; }

 private:
  std::function<double(const Variables&)> f_;
  std::string description_;
  bool is_constant_ = false;
  Source source_;
};

}  // namespace forceline::closure
