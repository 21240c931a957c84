#include "closure/field.hpp"

#include <sstream>

#include "closure/drift_presets.hpp"

namespace forceline::closure {

Field::Field()
    : f_([](const Variables&) { return 0.0; }), description_("constant 0"), is_constant_(true) {}

Field Field::constant(double value) {
  Field f;
  f.f_ = [value](const Variables&) { return value; };
  std::ostringstream s;
  s.precision(17);
  s << "constant " << value;
  f.description_ = s.str();
  f.is_constant_ = true;
  f.source_.value = value;
  return f;
}

Field Field::expression(const std::string& text) {
  Expression e(text);
  Field f;
  f.f_ = [e](const Variables& v) { return e(v); };
  f.description_ = "expression " + text;
  f.source_ = {Source::Kind::expression, 0.0, text, nullptr};
  return f;
}

Field Field::table(Table t) {
  t.validate();
  Field f;
  const bool scaled = t.lateral_scaled_by_Rz;
  f.description_ = "table " + std::to_string(t.x.size()) + " x " +
                   std::to_string(t.z.empty() ? 1 : t.z.size()) +
                   (scaled ? " in (x/Rz, z)" : " in (x, z)");
  auto shared = std::make_shared<const Table>(std::move(t));
  f.f_ = [shared, scaled](const Variables& v) {
    const double lateral = scaled ? (v.Rz > 0 ? v.x / v.Rz : 0.0) : v.x;
    return (*shared)(lateral, v.z);
  };
  f.source_ = {Source::Kind::table, 0.0, "", shared};
  return f;
}

Field Field::preset(const std::string& name) {
  const DriftPreset& p = find_drift_preset(name);
  Field f;
  auto u = p.u;
  f.f_ = [u](const Variables& v) { return u(v.x, v.z, v.R, v.Rz); };
  f.description_ = "preset " + p.name + " (" + p.equation + ")";
  f.source_ = {Source::Kind::preset, 0.0, name, nullptr};
  return f;
}

Field Field::function(std::function<double(const Variables&)> fn, std::string description) {
  Field f;
  f.f_ = std::move(fn);
  f.description_ = std::move(description);
  f.source_.kind = Source::Kind::function;
  return f;
}

}  // namespace forceline::closure
