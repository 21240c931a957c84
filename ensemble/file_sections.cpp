#include "ensemble/file_sections.hpp"

#include <cmath>
#include <string>

namespace forceline::ensemble::detail {

// Tripwire: a field added to core::Wall must be added to write_walls and read_walls below
// (and to docs/FORMATS.md), or a state or a resumed run would silently lose it.
static_assert(sizeof(core::Wall) == 112, "core::Wall changed: update ensemble/file_sections.cpp");

namespace {
const char* kUnits =
    "reduced units: length d_p (mean diameter), mass m_p (mass of a sphere of diameter d_p), "
    "time sqrt(d_p/g), velocity sqrt(g d_p), force m_p g, torque m_p g d_p";
}  // namespace

[[noreturn]] void bad(const std::string& where, const std::string& what) {
  throw io::h5::Error(where + ": " + what);
}

void write_provenance(io::h5::Group& g, const Provenance& p, const char* format) {
  g.set_attribute("format", format);
  g.set_attribute("schema_version", kSchemaVersion);
  g.set_attribute("experiment", p.experiment.dump());
  g.set_attribute("experiment_name", p.experiment.value("name", std::string("experiment")));
  g.set_attribute("seed", p.seed);
  g.set_attribute("realisation", p.realisation);
  g.set_attribute("threads_per_realisation", static_cast<std::int64_t>(p.threads));
  g.set_attribute("code_version", p.code_version.empty() ? code_version() : p.code_version);
  g.set_attribute("units", kUnits);
}

// Format and schema version first, so a foreign or newer file is named as such.
void check_format(const io::h5::Group& g, const char* format) {
  if (!g.has_attribute("format"))
    bad(g.file(),
        std::string("not a forceline file (no 'format' attribute; expected ") + format + ")");
  const std::string f = g.string_attribute("format");
  if (f != format) bad(g.file(), "is a '" + f + "' file, expected '" + format + "'");
  const std::int64_t v = g.integer_attribute("schema_version");
  if (v > kSchemaVersion)
    bad(g.file(), "schema version " + std::to_string(v) + " is newer than this forceline's (" +
                      std::to_string(kSchemaVersion) + "): use a newer forceline");
  if (v < 1) bad(g.file(), "invalid schema version " + std::to_string(v));
}

Provenance read_provenance(const io::h5::Group& g) {
  Provenance p;
  try {
    p.experiment = io::parse_json(g.string_attribute("experiment"), "attribute 'experiment'");
  } catch (const io::ConfigError& e) {
    bad(g.where(""), e.what());
  }
  p.seed = g.unsigned_attribute("seed");
  p.realisation = g.integer_attribute("realisation");
  p.threads = static_cast<int>(g.integer_attribute("threads_per_realisation"));
  p.code_version = g.string_attribute("code_version");
  return p;
}

void write_particles(io::h5::Group g, const core::Particles& p, bool checkpointed_only) {
  p.for_each_field([&](const char* name, const auto& v, bool ckpt) {
    if (!checkpointed_only || ckpt) g.write(name, v);
  });
}

core::Particles read_particles(const io::h5::Group& g, bool checkpointed_only) {
  core::Particles p;
  const std::size_t n = g.shape("x").rows;
  p.for_each_field([&](const char* name, auto& v, bool ckpt) {
    using T = typename std::decay_t<decltype(v)>::value_type;
    if (checkpointed_only && !ckpt) {
      v.assign(n, T{});
      return;
    }
    v = g.read<T>(name);
    if (v.size() != n)
      bad(g.where(name), std::to_string(v.size()) + " values, expected " + std::to_string(n) +
                             " (as /particles/x)");
  });
  for (std::size_t i = 0; i < n; ++i) {
    if (!(p.radius[i] > 0 && std::isfinite(p.radius[i])) ||
        !(p.mass[i] > 0 && std::isfinite(p.mass[i])))
      bad(g.where("radius"),
          "particle " + std::to_string(i) + " has a non-positive radius or mass");
  }
  return p;
}

void write_walls(io::h5::Group& g, const std::vector<core::Wall>& walls) {
  nlohmann::json names = nlohmann::json::array();
  std::vector<std::int32_t> kind, axis;
  std::vector<double> mu, position, cx, cy, radius, zlo, zhi, velocity;
  for (const auto& w : walls) {
    names.push_back(w.name);
    kind.push_back(w.kind == core::WallKind::plane ? 0 : 1);
    axis.push_back(w.axis);
    mu.push_back(w.mu);
    position.push_back(w.position);
    cx.push_back(w.cx);
    cy.push_back(w.cy);
    radius.push_back(w.radius);
    zlo.push_back(w.zlo);
    zhi.push_back(w.zhi);
    velocity.push_back(w.velocity);
  }
  g.set_attribute("names", names.dump());
  g.set_attribute("kind_values",
                  "0 = plane normal to axis (0 x, 1 y, 2 z) at position; 1 = cylinder along z");
  g.write("kind", kind);
  g.write("axis", axis);
  g.write("mu", mu);
  g.write("position", position);
  g.write("cx", cx);
  g.write("cy", cy);
  g.write("radius", radius);
  g.write("zlo", zlo);
  g.write("zhi", zhi);
  g.write("velocity", velocity);
}

std::vector<core::Wall> read_walls(const io::h5::Group& g) {
  nlohmann::json names;
  try {
    names = nlohmann::json::parse(g.string_attribute("names"));
  } catch (const nlohmann::json::exception& e) {
    bad(g.where(""), std::string("attribute 'names' is not a JSON array: ") + e.what());
  }
  if (!names.is_array()) bad(g.where(""), "attribute 'names' is not a JSON array");
  const std::size_t nw = names.size();
  auto ints = [&](const char* n) {
    auto v = g.read<std::int32_t>(n);
    if (v.size() != nw)
      bad(g.where(n), std::to_string(v.size()) + " values for " + std::to_string(nw) + " walls");
    return v;
  };
  auto reals = [&](const char* n) {
    auto v = g.read<double>(n);
    if (v.size() != nw)
      bad(g.where(n), std::to_string(v.size()) + " values for " + std::to_string(nw) + " walls");
    return v;
  };
  const auto kind = ints("kind"), axis = ints("axis");
  const auto mu = reals("mu"), position = reals("position"), cx = reals("cx"), cy = reals("cy"),
             radius = reals("radius"), zlo = reals("zlo"), zhi = reals("zhi"),
             velocity = reals("velocity");
  std::vector<core::Wall> walls(nw);
  for (std::size_t w = 0; w < nw; ++w) {
    if (!names[w].is_string())
      bad(g.where(""), "wall name " + std::to_string(w) + " is not a string");
    if (kind[w] != 0 && kind[w] != 1)
      bad(g.where("kind"), "wall " + std::to_string(w) + ": unknown kind");
    if (axis[w] < 0 || axis[w] > 2)
      bad(g.where("axis"), "wall " + std::to_string(w) + ": axis not 0, 1 or 2");
    auto& x = walls[w];
    x.name = names[w].get<std::string>();
    x.kind = kind[w] == 0 ? core::WallKind::plane : core::WallKind::cylinder;
    x.axis = axis[w];
    x.mu = mu[w];
    x.position = position[w];
    x.cx = cx[w];
    x.cy = cy[w];
    x.radius = radius[w];
    x.zlo = zlo[w];
    x.zhi = zhi[w];
    x.velocity = velocity[w];
  }
  return walls;
}

}  // namespace forceline::ensemble::detail
