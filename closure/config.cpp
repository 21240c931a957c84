#include "closure/config.hpp"

#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <vector>

namespace forceline::closure {

namespace {

using io::JsonReader;
using nlohmann::json;
using Open = JsonReader::Open;

constexpr double inf = std::numeric_limits<double>::infinity();

Table read_table(JsonReader t) {
  Table table;
  table.x = t.numbers("x", 0);
  if (t.has("z")) table.z = t.numbers("z", 0);
  if (table.z.empty()) {
    table.values = t.numbers("values", 0);
  } else {
    const auto rows = t.number_rows("values");
    if (rows.size() != table.z.size())
      t.fail("values",
             "expected an array of " + std::to_string(table.z.size()) + " rows (one per z)");
    for (std::size_t i = 0; i < rows.size(); ++i) {
      if (rows[i].size() != table.x.size())
        t.fail("values/" + std::to_string(i),
               "expected " + std::to_string(table.x.size()) + " values (one per x)");
      table.values.insert(table.values.end(), rows[i].begin(), rows[i].end());
    }
  }
  table.lateral_scaled_by_Rz = t.choice("lateral", {"x", "x/Rz"}, "x") == "x/Rz";
  t.finish();
  return table;
}

// The field at parent/key: a number, or an object with exactly one of preset / expression /
// table (presets are drift fields only).
Field read_field(JsonReader& parent, const std::string& key, bool allow_preset) {
  parent.mark_read(key);
  const json& v = parent.json().at(key);
  if (v.is_number()) {
    const double d = v.get<double>();
    if (!std::isfinite(d)) parent.fail(key, "must be finite");
    return Field::constant(d);
  }
  if (!v.is_object())
    parent.fail(key, "expected a number or an object with one of 'preset', 'expression', 'table'");
  JsonReader n(v, parent.file(), parent.path() + "/" + key);
  const int count =
      (n.has("preset") ? 1 : 0) + (n.has("expression") ? 1 : 0) + (n.has("table") ? 1 : 0);
  if (count != 1) n.fail("expected exactly one of 'preset', 'expression', 'table'");
  Field f;
  const std::string what = n.has("preset")       ? "preset"
                           : n.has("expression") ? "expression"
                                                 : "table";
  if (what == "preset" && !allow_preset)
    n.fail("preset", "presets are drift fields (eqs. 2.7-2.9)");
  try {
    if (what == "preset") f = Field::preset(n.string("preset"));
    if (what == "expression") f = Field::expression(n.string("expression"));
    if (what == "table") f = Field::table(read_table(n.object("table")));
  } catch (const std::invalid_argument& e) {
    n.fail(what, e.what());
  }
  n.finish();
  return f;
}

void read_surface(JsonReader& g, std::vector<double>& x, std::vector<double>& h) {
  JsonReader s = g.object("surface");
  x = s.numbers("x", 0);
  h = s.numbers("h", 0);
  s.finish();
}

Geometry read_pile(JsonReader& g) {
  const std::string c = g.choice("coordinates", {"axisymmetric", "cartesian"}, "axisymmetric");
  const Coordinates coords = c == "cartesian" ? Coordinates::cartesian : Coordinates::axisymmetric;
  if (g.has("surface")) {
    if (g.has("angle_of_repose_deg") || g.has("radius"))
      g.fail("surface", "give either 'surface' or 'radius' with 'angle_of_repose_deg'");
    std::vector<double> x, h;
    read_surface(g, x, h);
    return Geometry::surface_pile(coords, x, h);
  }
  const double R = g.number_in("radius", 0, inf, Open::lo);
  const double phi = g.number_in("angle_of_repose_deg", 0, 90, Open::both);
  return Geometry::cone_pile(coords, R, phi);
}

Geometry read_silo(JsonReader& g) {
  const bool cart = g.choice("coordinates", {"axisymmetric", "cartesian"}) == "cartesian";
  const double R = g.number_in(cart ? "half_width" : "radius", 0, inf, Open::lo);
  if (cart && g.has("radius")) g.fail("radius", "a Cartesian silo takes 'half_width'");
  if (!cart && g.has("half_width")) g.fail("half_width", "an axisymmetric silo takes 'radius'");
  const double H = g.number_in("height", 0, inf, Open::lo);
  const double alpha = g.number("wall_alpha", 0.0);
  const bool symmetric = g.boolean("symmetric", true);
  if (!cart && !symmetric) g.fail("symmetric", "an axisymmetric silo is always symmetric");
  return Geometry::silo(cart ? Coordinates::cartesian : Coordinates::axisymmetric, R, H, alpha,
                        symmetric);
}

Geometry read_inward_silo(JsonReader& g) {
  const double alpha = g.number("wall_alpha", 0.0);
  if (g.has("coordinates")) g.choice("coordinates", {"axisymmetric"});
  if (g.has("surface")) {
    if (g.has("surface_angle_deg") || g.has("radius") || g.has("height"))
      g.fail("surface", "give either 'surface' or 'radius', 'height', 'surface_angle_deg'");
    std::vector<double> x, h;
    read_surface(g, x, h);
    return Geometry::surface_inward_silo(x, h, alpha);
  }
  const double R = g.number_in("radius", 0, inf, Open::lo);
  const double H = g.number_in("height", 0, inf, Open::lo);
  const double a = g.number_in("surface_angle_deg", 0, 90, Open::both);
  return Geometry::inward_sloping_silo(R, H, a, alpha);
}

Geometry read_periodic(JsonReader& g) {
  const double x0 = g.number("x_min"), x1 = g.number("x_max");
  if (!(x1 > x0)) g.fail("x_max", "must be greater than x_min");
  const double H = g.number_in("height", 0, inf, Open::lo);
  if (g.has("coordinates")) g.choice("coordinates", {"cartesian"});
  return Geometry::periodic(x0, x1, H);
}

Geometry read_geometry(JsonReader g) {
  const std::string kind = g.choice("kind", {"pile", "silo", "inward_silo", "periodic"});
  Geometry geo;
  try {
    geo = kind == "pile"          ? read_pile(g)
          : kind == "silo"        ? read_silo(g)
          : kind == "inward_silo" ? read_inward_silo(g)
                                  : read_periodic(g);
  } catch (const std::invalid_argument& e) {
    g.fail(e.what());
  }
  g.finish();
  return geo;
}

void read_grid(JsonReader grid, Problem& p) {
  p.lateral_cells = static_cast<int>(grid.integer_in("lateral_cells", p.lateral_cells, 3, 1 << 20));
  p.depth_steps = static_cast<int>(grid.integer_in("depth_steps", p.depth_steps, 1, 1 << 24));
  p.store_every = static_cast<int>(grid.integer_in("store_every", p.store_every, 1, 1 << 24));
  // the solution keeps four (levels x cells) tables: refuse what cannot fit in memory
  const double stored = (static_cast<double>(p.depth_steps) / p.store_every + 2) *
                        (static_cast<double>(p.lateral_cells) + 1);
  if (stored > static_cast<double>(1 << 27))
    grid.fail("store_every",
              "depth_steps / store_every x lateral_cells = " + std::to_string(stored) +
                  " stored values per field (over 2^27, 1 GiB): raise store_every");
  grid.finish();
}

void read_scheme(JsonReader s, Problem& p) {
  p.scheme =
      s.choice("depth", {"crank_nicolson", "backward_euler"}, "crank_nicolson") == "backward_euler"
          ? DepthScheme::backward_euler
          : DepthScheme::crank_nicolson;
  p.startup_steps = static_cast<int>(s.integer_in("startup_steps", p.startup_steps, 0, 1 << 24));
  s.finish();
}

OutputOptions read_output(JsonReader o) {
  OutputOptions out;
  out.hdf5 = o.boolean("hdf5", out.hdf5);
  out.csv = o.boolean("csv", out.csv);
  out.csv_field = o.boolean("csv_field", out.csv_field);
  o.finish();
  return out;
}

// ---- writing -------------------------------------------------------------------------------

json field_json(const Field& f, const char* key) {
  const Field::Source& s = f.source();
  switch (s.kind) {
    case Field::Source::Kind::constant:
      return s.value;
    case Field::Source::Kind::expression:
      return {{"expression", s.text}};
    case Field::Source::Kind::preset:
      return {{"preset", s.text}};
    case Field::Source::Kind::table: {
      const Table& t = *s.table;
      json table = {{"x", t.x}};
      if (t.z.empty()) {
        table["values"] = t.values;
      } else {
        table["z"] = t.z;
        json rows = json::array();
        for (std::size_t i = 0; i < t.z.size(); ++i)
          rows.push_back(std::vector<double>(t.values.begin() + i * t.x.size(),
                                             t.values.begin() + (i + 1) * t.x.size()));
        table["values"] = rows;
      }
      if (t.lateral_scaled_by_Rz) table["lateral"] = "x/Rz";
      return {{"table", table}};
    }
    case Field::Source::Kind::function:
      break;
  }
  throw std::invalid_argument(std::string(key) + ": " + f.description() +
                              " is made in code and has no JSON form");
}

json geometry_json(const Geometry& g) {
  const char* coords = g.coordinates == Coordinates::cartesian ? "cartesian" : "axisymmetric";
  const double alpha = g.right_boundary.alpha;
  const json surface = {{"x", g.surface_x}, {"h", g.surface_h}};
  if (g.kind == GeometryKind::silo)
    return {{"kind", "silo"},
            {"coordinates", coords},
            {g.coordinates == Coordinates::cartesian ? "half_width" : "radius", g.radius},
            {"height", g.depth},
            {"wall_alpha", alpha},
            {"symmetric", g.left_boundary.kind != BoundaryKind::wall}};
  if (g.kind == GeometryKind::cone_pile)
    return {{"kind", "pile"},
            {"coordinates", coords},
            {"radius", g.radius},
            {"angle_of_repose_deg", g.angle_deg}};
  if (g.kind == GeometryKind::surface_pile)
    return {{"kind", "pile"}, {"coordinates", coords}, {"surface", surface}};
  if (g.kind == GeometryKind::inward_sloping_silo)
    return {{"kind", "inward_silo"},
            {"radius", g.radius},
            {"height", g.depth},
            {"surface_angle_deg", g.angle_deg},
            {"wall_alpha", alpha}};
  if (g.kind == GeometryKind::surface_inward_silo)
    return {{"kind", "inward_silo"}, {"surface", surface}, {"wall_alpha", alpha}};
  if (g.kind == GeometryKind::periodic)
    return {{"kind", "periodic"},
            {"x_min", g.left.v.front()},
            {"x_max", g.right.v.front()},
            {"height", g.depth}};
  throw std::invalid_argument(std::string("geometry '") + to_string(g.kind) +
                              "' is made in code and has no JSON form");
}

}  // namespace

ClosureConfig from_json(const json& j, const std::string& path) {
  const std::string file = std::filesystem::path(path).filename().string();
  ClosureConfig cfg;
  cfg.source_text = j.dump(1) + "\n";
  JsonReader top(j, file);
  cfg.name = top.string("name", std::filesystem::path(path).stem().string());
  if (cfg.name.empty() || cfg.name.find_first_of("/\\") != std::string::npos)
    top.fail("name", "must be a non-empty file stem without '/'");
  cfg.description = top.string("description", "");
  Problem& p = cfg.problem;
  p.geometry = read_geometry(top.object("geometry"));
  if (!top.has("drift")) top.fail("drift", "missing (a number, or preset / expression / table)");
  p.drift = read_field(top, "drift", true);
  if (top.has("diffusivity")) {
    const json& d = top.json().at("diffusivity");
    if (d.is_number() && !(d.get<double>() >= 0))
      top.fail("diffusivity", "must be >= 0 (D is a variance rate, eq. 2.4)");
    p.diffusivity = read_field(top, "diffusivity", false);
  }
  p.rho_g = top.number_in("rho_g", 0, inf, Open::none);
  if (top.has("top_load")) {
    const Field load = read_field(top, "top_load", false);
    if (!(p.geometry.area(0.0) > 0))
      top.fail("top_load", "the region has zero width at z = 0 (a pile's apex): no surcharge");
    const Geometry& g = p.geometry;
    p.initial = [load, R = g.radius, Rz = g.right(0.0), H = g.depth](double x) {
      return load(Variables{x, 0.0, R, Rz, H});
    };
    cfg.top_load = load;
  }
  if (top.has("grid")) read_grid(top.object("grid"), p);
  if (top.has("scheme")) read_scheme(top.object("scheme"), p);
  if (top.has("output")) cfg.output = read_output(top.object("output"));
  top.finish();
  try {
    p.validate();
  } catch (const std::invalid_argument& e) {
    throw io::ConfigError(file + ": " + e.what());
  }
  return cfg;
}

json to_json(const ClosureConfig& c) {
  const Problem& p = c.problem;
  const Problem defaults;
  if (p.z_start != defaults.z_start)
    throw std::invalid_argument("z_start " + std::to_string(p.z_start) + " has no JSON form");
  if (p.initial && !c.top_load)
    throw std::invalid_argument("an initial sigma_zz made in code has no JSON form");
  // grid: lateral_cells and depth_steps always (where the file gave none, Problem's defaults
  // 200 and 1000 are written out, as the pipeline writes them); store_every, scheme and
  // output only where they differ from their defaults
  json j = {{"name", c.name},
            {"description", c.description},
            {"geometry", geometry_json(p.geometry)},
            {"drift", field_json(p.drift, "drift")},
            {"diffusivity", field_json(p.diffusivity, "diffusivity")},
            {"rho_g", p.rho_g},
            {"grid", {{"lateral_cells", p.lateral_cells}, {"depth_steps", p.depth_steps}}}};
  if (p.store_every != defaults.store_every) j["grid"]["store_every"] = p.store_every;
  if (c.top_load) j["top_load"] = field_json(*c.top_load, "top_load");
  if (p.scheme != defaults.scheme || p.startup_steps != defaults.startup_steps)
    j["scheme"] = {{"depth", to_string(p.scheme)}, {"startup_steps", p.startup_steps}};
  const OutputOptions out;
  if (c.output.hdf5 != out.hdf5 || c.output.csv != out.csv || c.output.csv_field != out.csv_field)
    j["output"] = {
        {"hdf5", c.output.hdf5}, {"csv", c.output.csv}, {"csv_field", c.output.csv_field}};
  return j;
}

ClosureConfig parse_config(const std::string& text, const std::string& filename) {
  const std::string file = std::filesystem::path(filename).filename().string();
  ClosureConfig cfg = from_json(io::parse_json(text, file), filename);
  cfg.source_text = text;
  return cfg;
}

ClosureConfig load_config(const std::string& path) {
  return parse_config(io::read_json_text(path), path);
}

}  // namespace forceline::closure
