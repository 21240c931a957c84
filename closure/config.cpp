#include "closure/config.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

namespace forceline::closure {

namespace {

using nlohmann::json;

// A JSON object being read, with its pointer path for messages. Every key read is recorded;
// finish() rejects the rest.
class Node {
 public:
  Node(const json& j, std::string path, const std::string& file)
      : j_(j), path_(std::move(path)), file_(file) {
    if (!j_.is_object()) fail_at(path_, "expected an object");
  }

  [[noreturn]] void fail_at(const std::string& path, const std::string& what) const {
    throw ConfigError(file_ + ": " + (path.empty() ? "/" : path) + ": " + what);
  }
  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    fail_at(at(key), what);
  }
  std::string at(const std::string& key) const { return path_ + "/" + key; }
  const std::string& path() const { return path_; }
  const std::string& file() const { return file_; }

  bool has(const std::string& key) {
    seen_.insert(key);
    return j_.contains(key);
  }
  const json& raw(const std::string& key) {
    seen_.insert(key);
    return j_.at(key);
  }
  Node object(const std::string& key) {
    if (!has(key)) fail(key, "missing (expected an object)");
    return Node(j_.at(key), at(key), file_);
  }
  double number(const std::string& key) {
    if (!has(key)) fail(key, "missing (expected a number)");
    const json& v = j_.at(key);
    if (!v.is_number()) fail(key, "expected a number");
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(key, "expected a finite number");
    return d;
  }
  double number(const std::string& key, double fallback) {
    return has(key) ? number(key) : fallback;
  }
  double number_in(const std::string& key, double lo, double hi, bool open_lo, bool open_hi) {
    const double d = number(key);
    check_range(key, d, lo, hi, open_lo, open_hi);
    return d;
  }
  double number_in(const std::string& key, double fallback, double lo, double hi, bool open_lo,
                   bool open_hi) {
    if (!has(key)) return fallback;
    return number_in(key, lo, hi, open_lo, open_hi);
  }
  int integer(const std::string& key, int fallback, int lo, int hi) {
    if (!has(key)) return fallback;
    const json& v = j_.at(key);
    if (!v.is_number_integer()) fail(key, "expected an integer");
    const long long i = v.get<long long>();
    if (i < lo || i > hi)
      fail(key, "out of range: " + std::to_string(i) + " (expected " + std::to_string(lo) + " to " +
                    std::to_string(hi) + ")");
    return static_cast<int>(i);
  }
  bool boolean(const std::string& key, bool fallback) {
    if (!has(key)) return fallback;
    const json& v = j_.at(key);
    if (!v.is_boolean()) fail(key, "expected true or false");
    return v.get<bool>();
  }
  std::string string(const std::string& key) {
    if (!has(key)) fail(key, "missing (expected a string)");
    const json& v = j_.at(key);
    if (!v.is_string()) fail(key, "expected a string");
    return v.get<std::string>();
  }
  std::string string(const std::string& key, const std::string& fallback) {
    return has(key) ? string(key) : fallback;
  }
  std::string choice(const std::string& key, std::initializer_list<const char*> options,
                     const char* fallback = nullptr) {
    if (!has(key)) {
      if (fallback) return fallback;
      fail(key, "missing (expected one of " + list(options) + ")");
    }
    const std::string s = string(key);
    for (const char* o : options)
      if (s == o) return s;
    fail(key, "'" + s + "' is not one of " + list(options));
  }
  std::vector<double> numbers(const std::string& key) {
    if (!has(key)) fail(key, "missing (expected an array of numbers)");
    return numbers_of(j_.at(key), at(key));
  }
  std::vector<double> numbers_of(const json& v, const std::string& path) const {
    if (!v.is_array()) fail_at(path, "expected an array of numbers");
    std::vector<double> out;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!v[i].is_number()) fail_at(path + "/" + std::to_string(i), "expected a number");
      out.push_back(v[i].get<double>());
      if (!std::isfinite(out.back()))
        fail_at(path + "/" + std::to_string(i), "expected a finite number");
    }
    return out;
  }
  void finish() const {
    for (auto it = j_.begin(); it != j_.end(); ++it)
      if (!seen_.count(it.key())) fail(it.key(), "unknown key");
  }
  // Marks keys that another reader handles.
  void allow(std::initializer_list<const char*> keys) {
    for (const char* k : keys) seen_.insert(k);
  }
  const json& value() const { return j_; }

 private:
  const json& j_;
  std::string path_;
  const std::string& file_;
  std::set<std::string> seen_;

  static std::string list(std::initializer_list<const char*> options) {
    std::string s;
    for (const char* o : options) s += (s.empty() ? "" : ", ") + std::string("'") + o + "'";
    return s;
  }
  void check_range(const std::string& key, double d, double lo, double hi, bool open_lo,
                   bool open_hi) const {
    const bool ok = (open_lo ? d > lo : d >= lo) && (open_hi ? d < hi : d <= hi);
    if (!ok) {
      std::ostringstream s;
      s << "out of range: " << d << " (expected " << (open_lo ? "> " : ">= ") << lo;
      if (std::isfinite(hi)) s << " and " << (open_hi ? "< " : "<= ") << hi;
      s << ")";
      fail(key, s.str());
    }
  }
};

constexpr double inf = std::numeric_limits<double>::infinity();

// A field: a number, or an object with exactly one of preset / expression / table.
Field parse_field(const json& v, const std::string& path, const std::string& file,
                  bool allow_preset) {
  if (v.is_number()) {
    const double d = v.get<double>();
    if (!std::isfinite(d)) throw ConfigError(file + ": " + path + ": expected a finite number");
    return Field::constant(d);
  }
  if (!v.is_object())
    throw ConfigError(file + ": " + path +
                      ": expected a number or an object with one of 'preset', 'expression', "
                      "'table'");
  Node n(v, path, file);
  const int count = (v.contains("preset") ? 1 : 0) + (v.contains("expression") ? 1 : 0) +
                    (v.contains("table") ? 1 : 0);
  if (count != 1) n.fail_at(path, "expected exactly one of 'preset', 'expression', 'table'");
  Field f;
  if (n.has("preset")) {
    if (!allow_preset) n.fail("preset", "presets are drift fields (eqs. 2.7-2.9)");
    try {
      f = Field::preset(n.string("preset"));
    } catch (const std::invalid_argument& e) {
      n.fail("preset", e.what());
    }
  } else if (n.has("expression")) {
    try {
      f = Field::expression(n.string("expression"));
    } catch (const std::invalid_argument& e) {
      n.fail("expression", e.what());
    }
  } else {
    Node t = n.object("table");
    Table table;
    table.x = t.numbers("x");
    if (t.has("z")) table.z = t.numbers("z");
    if (!t.has("values")) t.fail("values", "missing (expected an array)");
    const json& vals = t.raw("values");
    if (table.z.empty()) {
      table.values = t.numbers_of(vals, t.at("values"));
    } else {
      if (!vals.is_array() || vals.size() != table.z.size())
        t.fail("values",
               "expected an array of " + std::to_string(table.z.size()) + " rows (one per z)");
      for (std::size_t i = 0; i < vals.size(); ++i) {
        const auto row = t.numbers_of(vals[i], t.at("values") + "/" + std::to_string(i));
        if (row.size() != table.x.size())
          t.fail_at(t.at("values") + "/" + std::to_string(i),
                    "expected " + std::to_string(table.x.size()) + " values (one per x)");
        table.values.insert(table.values.end(), row.begin(), row.end());
      }
    }
    table.lateral_scaled_by_Rz = t.choice("lateral", {"x", "x/Rz"}, "x") == "x/Rz";
    t.finish();
    try {
      f = Field::table(std::move(table));
    } catch (const std::invalid_argument& e) {
      n.fail("table", e.what());
    }
  }
  n.finish();
  return f;
}

void parse_surface(Node& g, std::vector<double>& x, std::vector<double>& h) {
  Node s = g.object("surface");
  x = s.numbers("x");
  h = s.numbers("h");
  s.finish();
}

Geometry parse_geometry(Node g) {
  const std::string kind = g.choice("kind", {"pile", "silo", "inward_silo", "periodic"});
  Geometry geo;
  try {
    if (kind == "pile") {
      const std::string c = g.choice("coordinates", {"axisymmetric", "cartesian"}, "axisymmetric");
      const Coordinates coords =
          c == "cartesian" ? Coordinates::cartesian : Coordinates::axisymmetric;
      if (g.has("surface")) {
        if (g.has("angle_of_repose_deg") || g.has("radius"))
          g.fail("surface", "give either 'surface' or 'radius' with 'angle_of_repose_deg'");
        std::vector<double> x, h;
        parse_surface(g, x, h);
        geo = Geometry::surface_pile(coords, x, h);
      } else {
        const double R = g.number_in("radius", 0, inf, true, false);
        const double phi = g.number_in("angle_of_repose_deg", 0, 90, true, true);
        geo = Geometry::cone_pile(coords, R, phi);
      }
    } else if (kind == "silo") {
      const std::string c = g.choice("coordinates", {"axisymmetric", "cartesian"});
      const bool cart = c == "cartesian";
      const double R = cart ? g.number_in("half_width", 0, inf, true, false)
                            : g.number_in("radius", 0, inf, true, false);
      if (cart && g.has("radius")) g.fail("radius", "a Cartesian silo takes 'half_width'");
      if (!cart && g.has("half_width")) g.fail("half_width", "an axisymmetric silo takes 'radius'");
      const double H = g.number_in("height", 0, inf, true, false);
      const double alpha = g.number("wall_alpha", 0.0);
      const bool symmetric = g.boolean("symmetric", true);
      if (!cart && !symmetric) g.fail("symmetric", "an axisymmetric silo is always symmetric");
      geo = Geometry::silo(cart ? Coordinates::cartesian : Coordinates::axisymmetric, R, H, alpha,
                           symmetric);
    } else if (kind == "inward_silo") {
      const double alpha = g.number("wall_alpha", 0.0);
      if (g.has("surface")) {
        if (g.has("surface_angle_deg") || g.has("radius") || g.has("height"))
          g.fail("surface", "give either 'surface' or 'radius', 'height', 'surface_angle_deg'");
        std::vector<double> x, h;
        parse_surface(g, x, h);
        geo = Geometry::surface_inward_silo(x, h, alpha);
      } else {
        const double R = g.number_in("radius", 0, inf, true, false);
        const double H = g.number_in("height", 0, inf, true, false);
        const double a = g.number_in("surface_angle_deg", 0, 90, true, true);
        geo = Geometry::inward_sloping_silo(R, H, a, alpha);
      }
      if (g.has("coordinates") && g.choice("coordinates", {"axisymmetric"}) != "axisymmetric")
        g.fail("coordinates", "inward_silo is axisymmetric");
    } else {
      const double x0 = g.number("x_min"), x1 = g.number("x_max");
      if (!(x1 > x0)) g.fail("x_max", "must be greater than x_min");
      const double H = g.number_in("height", 0, inf, true, false);
      if (g.has("coordinates") && g.choice("coordinates", {"cartesian"}) != "cartesian")
        g.fail("coordinates", "periodic is Cartesian");
      geo = Geometry::periodic(x0, x1, H);
    }
  } catch (const std::invalid_argument& e) {
    g.fail_at(g.path(), e.what());
  }
  g.finish();
  return geo;
}

}  // namespace

ClosureConfig parse_config(const std::string& text, const std::string& filename) {
  const std::string file = std::filesystem::path(filename).filename().string();
  json j;
  // copying and comparing JSON recurse once per level: a crafted file thousands of levels
  // deep would overflow the stack (a configuration needs fewer than 10)
  constexpr int max_depth = 64;
  const auto depth_limit = [&](int depth, json::parse_event_t, json&) {
    if (depth > max_depth)
      throw ConfigError(file + ": JSON nested deeper than " + std::to_string(max_depth) +
                        " levels");
    return true;
  };
  try {
    j = json::parse(text, depth_limit);
  } catch (const json::exception& e) {  // a syntax error, or a number out of range (1e999)
    throw ConfigError(file + ": not valid JSON: " + e.what());
  }
  ClosureConfig cfg;
  cfg.source_text = text;
  Node top(j, "", file);
  cfg.name = top.string("name", std::filesystem::path(filename).stem().string());
  if (cfg.name.empty() || cfg.name.find_first_of("/\\") != std::string::npos)
    top.fail("name", "must be a non-empty file stem without '/'");
  cfg.description = top.string("description", "");
  Problem& p = cfg.problem;
  p.geometry = parse_geometry(top.object("geometry"));
  if (!top.has("drift")) top.fail("drift", "missing (a number, or preset / expression / table)");
  p.drift = parse_field(top.raw("drift"), "/drift", file, true);
  if (top.has("diffusivity")) {
    const json& d = top.raw("diffusivity");
    if (d.is_number() && !(d.get<double>() >= 0))
      top.fail("diffusivity", "must be >= 0 (D is a variance rate, eq. 2.4)");
    p.diffusivity = parse_field(d, "/diffusivity", file, false);
  }
  p.rho_g = top.number_in("rho_g", 0, inf, false, false);
  if (top.has("top_load")) {
    const Field load = parse_field(top.raw("top_load"), "/top_load", file, false);
    if (!(p.geometry.area(0.0) > 0))
      top.fail("top_load", "the region has zero width at z = 0 (a pile's apex): no surcharge");
    const Geometry& g = p.geometry;
    p.initial = [load, R = g.radius, Rz = g.right(0.0), H = g.depth](double x) {
      return load(Variables{x, 0.0, R, Rz, H});
    };
  }
  if (top.has("grid")) {
    Node grid = top.object("grid");
    p.lateral_cells = grid.integer("lateral_cells", p.lateral_cells, 3, 1 << 20);
    p.depth_steps = grid.integer("depth_steps", p.depth_steps, 1, 1 << 24);
    p.store_every = grid.integer("store_every", p.store_every, 1, 1 << 24);
    // the solution keeps four (levels x cells) tables: refuse what cannot fit in memory
    const double stored = (static_cast<double>(p.depth_steps) / p.store_every + 2) *
                          (static_cast<double>(p.lateral_cells) + 1);
    if (stored > static_cast<double>(1 << 27))
      grid.fail("store_every",
                "depth_steps / store_every x lateral_cells = " + std::to_string(stored) +
                    " stored values per field (over 2^27, 1 GiB): raise store_every");
    grid.finish();
  }
  if (top.has("scheme")) {
    Node s = top.object("scheme");
    p.scheme = s.choice("depth", {"crank_nicolson", "backward_euler"}, "crank_nicolson") ==
                       "backward_euler"
                   ? DepthScheme::backward_euler
                   : DepthScheme::crank_nicolson;
    p.startup_steps = s.integer("startup_steps", p.startup_steps, 0, 1 << 24);
    s.finish();
  }
  if (top.has("output")) {
    Node o = top.object("output");
    cfg.output.hdf5 = o.boolean("hdf5", true);
    cfg.output.csv = o.boolean("csv", true);
    cfg.output.csv_field = o.boolean("csv_field", false);
    o.finish();
  }
  top.finish();
  try {
    p.validate();
  } catch (const std::invalid_argument& e) {
    throw ConfigError(file + ": " + e.what());
  }
  return cfg;
}

ClosureConfig load_config(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw ConfigError(path + ": is a folder, not a JSON file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_config(ss.str(), path);
}

}  // namespace forceline::closure
