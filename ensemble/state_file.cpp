#include "ensemble/state_file.hpp"

#include <cmath>
#include <csignal>
#include <filesystem>
#include <random>
#include <sstream>

#include "io/atomic_write.hpp"

#ifndef FORCELINE_VERSION
#define FORCELINE_VERSION "unknown"
#endif

namespace forceline {
const char* build_git_revision();  // generated at build time (cmake/git_revision.cmake)
}

namespace forceline::ensemble {

namespace fs = std::filesystem;

// Tripwires: a field added to one of these structs must be added to the checkpoint writer
// and reader below (and to docs/FORMATS.md), or a resumed run would silently lose it.
static_assert(sizeof(RunProgress) == 128, "RunProgress changed: update ensemble/state_file.cpp");
static_assert(sizeof(core::Wall) == 112, "core::Wall changed: update ensemble/state_file.cpp");
static_assert(sizeof(core::Contact) == 96, "core::Contact changed: update ensemble/state_file.cpp");
// (NeighborRows::live and image are derived from the history and positions on restore)
static_assert(sizeof(core::DynamicState) == 336,
              "core::DynamicState changed: update ensemble/state_file.cpp");

namespace {

const char* kStateFormat = "forceline-state";
const char* kCheckpointFormat = "forceline-checkpoint";
const char* kUnits =
    "reduced units: length d_p (mean diameter), mass m_p (mass of a sphere of diameter d_p), "
    "time sqrt(d_p/g), velocity sqrt(g d_p), force m_p g, torque m_p g d_p";

[[noreturn]] void bad(const std::string& where, const std::string& what) {
  throw io::h5::Error(where + ": " + what);
}

// ---- common pieces -----------------------------------------------------------------------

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

std::vector<double> flat3(const std::vector<std::array<double, 3>>& v) {
  std::vector<double> f;
  f.reserve(3 * v.size());
  for (const auto& a : v) f.insert(f.end(), a.begin(), a.end());
  return f;
}

void write_box(io::h5::Group& g, const core::Box& b) {
  nlohmann::json j = {{"lo", b.lo}, {"hi", b.hi}, {"periodic", b.periodic}};
  g.set_attribute("box", j.dump());
}

core::Box read_box(const io::h5::Group& g) {
  core::Box b;
  try {
    const auto j = nlohmann::json::parse(g.string_attribute("box"));
    b.lo = j.at("lo").get<std::array<double, 3>>();
    b.hi = j.at("hi").get<std::array<double, 3>>();
    b.periodic = j.at("periodic").get<std::array<bool, 3>>();
  } catch (const nlohmann::json::exception& e) {
    bad(g.where(""), std::string("attribute 'box' is malformed: ") + e.what());
  }
  return b;
}

// Closes (writes) a file built in memory; the "fill" stage pauses with half of it on disk.
void close_pausing(io::h5::File& f, const std::string& tmp) {
  f.close([&] { io::fill_pause_point(tmp); });
}

}  // namespace

std::string code_version() {
  return std::string(FORCELINE_VERSION) + " (" + build_git_revision() + ")";
}

// ---- states ------------------------------------------------------------------------------

ParticleState capture_state(const core::Simulation& sim, bool planar) {
  ParticleState s;
  s.particles = sim.particles();
  s.contacts = sim.contacts();
  s.walls = sim.config().walls;
  for (std::size_t w = 0; w < s.walls.size(); ++w) s.wall_forces.push_back(sim.wall_force(w));
  s.box = sim.config().box;
  s.planar = planar;
  s.time = sim.time();
  s.step = sim.step_count();
  return s;
}

void write_state(const std::string& path, const ParticleState& s) {
  io::h5::Lock lock;
  io::write_atomically(path, [&](const std::string& tmp) {
    io::h5::File f = io::h5::File::create(tmp);
    io::h5::Group& root = f.root();
    write_provenance(root, s.provenance, kStateFormat);
    root.set_attribute("kind", s.kind);
    root.set_attribute("dimension", static_cast<std::int64_t>(s.planar ? 2 : 3));
    root.set_attribute("time", s.time);
    root.set_attribute("step", s.step);
    root.set_attribute("is_static", s.is_static);
    root.set_attribute("message", s.message);
    write_box(root, s.box);
    {
      io::h5::Group r = root.create_group("run");
      const RunRecord& q = s.record;
      r.set_attribute("inserted", q.inserted);
      r.set_attribute("removed", q.removed);
      r.set_attribute("retained", q.retained);
      r.set_attribute("steps", q.steps);
      r.set_attribute("wall_seconds", q.wall_seconds);
      r.set_attribute("packing_fraction", q.packing_fraction);
      r.set_attribute("angle_of_repose", q.angle_of_repose);
      r.set_attribute("coordination", q.coordination);
      r.set_attribute("coordination_no_rattlers", q.coordination_no_rattlers);
      r.set_attribute("rattler_fraction", q.rattler_fraction);
      r.set_attribute("contacts", q.contacts);
      r.set_attribute("phase_timers", q.phase_timers);
      r.set_attribute("static_energy", q.static_energy);
      r.set_attribute("static_energy_since", q.static_energy_since);
    }
    write_particles(root.create_group("particles"), s.particles, false);
    {
      io::h5::Group c = root.create_group("contacts");
      const std::size_t m = s.contacts.size();
      std::vector<std::int64_t> i_id(m), j_id(m);
      std::vector<std::int32_t> i_index(m), j_index(m), wall(m);
      std::vector<double> normal(3 * m), fn(3 * m), ft(3 * m), overlap(m);
      for (std::size_t k = 0; k < m; ++k) {
        const auto& q = s.contacts[k];
        i_index[k] = q.i;
        j_index[k] = q.j;
        wall[k] = q.j < 0 ? q.wall : -1;
        i_id[k] = s.particles.id[static_cast<std::size_t>(q.i)];
        j_id[k] = q.j < 0 ? -1 : s.particles.id[static_cast<std::size_t>(q.j)];
        const double v[9] = {q.nx, q.ny, q.nz, q.fnx, q.fny, q.fnz, q.ftx, q.fty, q.ftz};
        for (int a = 0; a < 3; ++a) {
          normal[3 * k + static_cast<std::size_t>(a)] = v[a];
          fn[3 * k + static_cast<std::size_t>(a)] = v[3 + a];
          ft[3 * k + static_cast<std::size_t>(a)] = v[6 + a];
        }
        overlap[k] = q.overlap;
      }
      c.write("i_id", i_id);
      c.write("j_id", j_id);
      c.write("i_index", i_index);
      c.write("j_index", j_index);
      c.write("wall", wall);
      c.write("normal", normal, 3);
      c.write("fn", fn, 3);
      c.write("ft", ft, 3);
      c.write("overlap", overlap);
    }
    {
      io::h5::Group w = root.create_group("walls");
      write_walls(w, s.walls);
      w.write("force", flat3(s.wall_forces), 3);
    }
    close_pausing(f, tmp);
  });
}

namespace {

ParticleState read_state_impl(const std::string& path, bool payload) {
  io::h5::Lock lock;
  io::h5::File f = io::h5::File::open(path);
  const io::h5::Group& root = f.root();
  check_format(root, kStateFormat);
  ParticleState s;
  s.provenance = read_provenance(root);
  s.kind = root.string_attribute("kind");
  s.planar = root.integer_attribute("dimension") == 2;
  s.time = root.number_attribute("time");
  s.step = root.integer_attribute("step");
  s.is_static = root.integer_attribute("is_static") != 0;
  s.message = root.string_attribute("message");
  s.box = read_box(root);
  {
    const io::h5::Group r = root.group("run");
    RunRecord& q = s.record;
    q.inserted = r.integer_attribute("inserted");
    q.removed = r.integer_attribute("removed");
    q.retained = r.integer_attribute("retained");
    q.steps = r.integer_attribute("steps");
    q.wall_seconds = r.number_attribute("wall_seconds");
    q.packing_fraction = r.number_attribute("packing_fraction");
    q.angle_of_repose = r.number_attribute("angle_of_repose");
    q.coordination = r.number_attribute("coordination");
    q.coordination_no_rattlers = r.number_attribute("coordination_no_rattlers");
    q.rattler_fraction = r.number_attribute("rattler_fraction");
    q.contacts = r.integer_attribute("contacts");
    q.phase_timers = r.string_attribute("phase_timers");
    // absent from the states written before a run could change its static criterion
    if (r.has_attribute("static_energy")) {
      q.static_energy = r.string_attribute("static_energy");
      q.static_energy_since = r.number_attribute("static_energy_since");
    }
  }
  if (!payload) return s;
  s.particles = read_particles(root.group("particles"), false);
  const std::size_t n = s.particles.size();
  const io::h5::Group w = root.group("walls");
  s.walls = read_walls(w);
  const std::size_t nw = s.walls.size();
  {
    const auto force = w.read<double>("force", nw > 0 ? 3 : 0);
    if (force.size() != 3 * nw) bad(w.where("force"), "expected " + std::to_string(nw) + " x 3");
    for (std::size_t k = 0; k < nw; ++k)
      s.wall_forces.push_back({force[3 * k], force[3 * k + 1], force[3 * k + 2]});
  }
  {
    const io::h5::Group c = root.group("contacts");
    const auto i_id = c.read<std::int64_t>("i_id");
    const std::size_t m = i_id.size();
    const auto j_id = c.read<std::int64_t>("j_id");
    const auto i_index = c.read<std::int32_t>("i_index");
    const auto j_index = c.read<std::int32_t>("j_index");
    const auto wall = c.read<std::int32_t>("wall");
    const auto overlap = c.read<double>("overlap");
    const std::size_t cols = m > 0 ? 3 : 0;
    const auto normal = c.read<double>("normal", cols);
    const auto fn = c.read<double>("fn", cols);
    const auto ft = c.read<double>("ft", cols);
    if (j_id.size() != m || i_index.size() != m || j_index.size() != m || wall.size() != m ||
        overlap.size() != m || normal.size() != 3 * m || fn.size() != 3 * m || ft.size() != 3 * m)
      bad(c.where(""),
          "contact datasets of different lengths (i_id has " + std::to_string(m) + ")");
    s.contacts.resize(m);
    for (std::size_t k = 0; k < m; ++k) {
      const bool to_wall = j_index[k] < 0;
      if (i_index[k] < 0 || static_cast<std::size_t>(i_index[k]) >= n || j_index[k] < -1 ||
          (j_index[k] >= 0 && static_cast<std::size_t>(j_index[k]) >= n) ||
          (to_wall && (wall[k] < 0 || static_cast<std::size_t>(wall[k]) >= nw)) ||
          (!to_wall && wall[k] != -1))
        bad(c.where(""),
            "contact " + std::to_string(k) + " refers to a particle or wall that does not exist");
      if (i_id[k] != s.particles.id[static_cast<std::size_t>(i_index[k])] ||
          j_id[k] != (to_wall ? -1 : s.particles.id[static_cast<std::size_t>(j_index[k])]))
        bad(c.where(""), "contact " + std::to_string(k) + ": ids do not match the particles' ids");
      auto& q = s.contacts[k];
      q.i = i_index[k];
      q.j = j_index[k];
      q.wall = to_wall ? wall[k] : -1;
      q.nx = normal[3 * k], q.ny = normal[3 * k + 1], q.nz = normal[3 * k + 2];
      q.fnx = fn[3 * k], q.fny = fn[3 * k + 1], q.fnz = fn[3 * k + 2];
      q.ftx = ft[3 * k], q.fty = ft[3 * k + 1], q.ftz = ft[3 * k + 2];
      q.overlap = overlap[k];
    }
  }
  return s;
}

}  // namespace

ParticleState read_state(const std::string& path) {
  return read_state_impl(path, true);
}
ParticleState read_state_header(const std::string& path) {
  return read_state_impl(path, false);
}

void write_xdmf(const std::string& xdmf_path, const std::string& h5_path, const ParticleState& s) {
  const std::string h5 = fs::path(h5_path).filename().string();
  const std::size_t n = s.particles.size();
  std::ostringstream x;
  x.precision(17);
  x << "<?xml version=\"1.0\" ?>\n<!-- ParaView: open this file (Xdmf3 reader); points are the "
       "particle centres, fields from "
    << h5
    << " -->\n<Xdmf Version=\"3.0\">\n <Domain>\n  <Grid Name=\"particles\" GridType=\"Uniform\">\n"
    << "   <Time Value=\"" << s.time << "\"/>\n"
    << "   <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"" << n
    << "\" NodesPerElement=\"1\"/>\n"
    << "   <Geometry GeometryType=\"X_Y_Z\">\n";
  auto item = [&](const char* name, const char* type, int precision) {
    x << "     <DataItem Dimensions=\"" << n << "\" NumberType=\"" << type << "\" Precision=\""
      << precision << "\" Format=\"HDF\">" << h5 << ":/particles/" << name << "</DataItem>\n";
  };
  item("x", "Float", 8);
  item("y", "Float", 8);
  item("z", "Float", 8);
  x << "   </Geometry>\n";
  s.particles.for_each_field([&](const char* name, const auto& v, bool) {
    using T = typename std::decay_t<decltype(v)>::value_type;
    const char* type = std::is_floating_point_v<T> ? "Float" : std::is_signed_v<T> ? "Int" : "UInt";
    x << "   <Attribute Name=\"" << name << "\" AttributeType=\"Scalar\" Center=\"Node\">\n";
    x << "  ";
    item(name, type, static_cast<int>(sizeof(T)));
    x << "   </Attribute>\n";
  });
  x << "  </Grid>\n </Domain>\n</Xdmf>\n";
  io::write_text_atomically(xdmf_path, x.str());
}

// ---- checkpoints -------------------------------------------------------------------------

Checkpoint make_checkpoint(const RealisationRunner& r, Provenance prov, double wall_seconds) {
  Checkpoint c;
  c.provenance = std::move(prov);
  c.particles = r.simulation().particles();
  c.dynamic = r.simulation().export_state();
  const core::Depositor& d = r.depositor();
  c.depositor.inserted = d.inserted();
  c.depositor.fills = d.fills();
  c.depositor.next_id = d.next_id();
  c.depositor.last_time = d.last_insert_time();
  c.depositor.rng = d.rng_state();
  c.progress = r.progress();
  c.wall_seconds = wall_seconds;
  return c;
}

void write_checkpoint(const std::string& path, const Checkpoint& c) {
  io::h5::Lock lock;
  io::write_atomically(path, [&](const std::string& tmp) {
    io::h5::File f = io::h5::File::create(tmp);
    io::h5::Group& root = f.root();
    write_provenance(root, c.provenance, kCheckpointFormat);
    const core::DynamicState& d = c.dynamic;
    root.set_attribute("step", d.step);
    root.set_attribute("time", d.time);
    root.set_attribute("force_rebuild", d.force_rebuild);
    root.set_attribute("setup_done", d.setup_done);
    root.set_attribute("wall_seconds", c.wall_seconds);
    write_particles(root.create_group("particles"), c.particles, true);
    root.write("prev_index", d.prev_index);
    {
      io::h5::Group g = root.create_group("neighbors");
      g.write("offsets", d.rows.offsets);
      g.write("j", d.rows.j);
      g.write("s0", d.rows.s0);
      g.write("s1", d.rows.s1);
      g.write("s2", d.rows.s2);
      g.write("reference_x", d.reference[0]);
      g.write("reference_y", d.reference[1]);
      g.write("reference_z", d.reference[2]);
    }
    {
      io::h5::Group g = root.create_group("walls");
      write_walls(g, d.walls);
      for (std::size_t w = 0; w < d.wall_shear.size(); ++w)
        g.write("shear_" + std::to_string(w), d.wall_shear[w], 3);
    }
    {
      io::h5::Group g = root.create_group("depositor");
      g.set_attribute("inserted", c.depositor.inserted);
      g.set_attribute("fills", c.depositor.fills);
      g.set_attribute("next_id", c.depositor.next_id);
      g.set_attribute("last_time", c.depositor.last_time);
      // the generator's text state as bytes in a checksummed dataset
      g.write("rng_state",
              std::vector<std::uint8_t>(c.depositor.rng.begin(), c.depositor.rng.end()));
    }
    {
      io::h5::Group g = root.create_group("progress");
      const RunProgress& p = c.progress;
      g.set_attribute("stage", static_cast<std::int64_t>(p.stage));
      g.set_attribute("lifting", p.lifting);
      g.set_attribute("pouring_done", p.pouring_done);
      g.set_attribute("level_time", p.level_time);
      g.set_attribute("level_count", p.level_count);
      g.set_attribute("below_since", p.below_since);
      g.set_attribute("removed", p.removed);
      g.set_attribute("fallen", p.fallen);
      g.set_attribute("finished", p.finished);
      g.set_attribute("is_static", p.is_static);
      g.set_attribute("time_limited", p.time_limited);
      g.set_attribute("static_energy", p.static_energy);
      g.set_attribute("static_energy_since", p.static_energy_since);
      g.set_attribute("message", p.message);
    }
    close_pausing(f, tmp);
  });
}

Checkpoint read_checkpoint(const std::string& path) {
  io::h5::Lock lock;
  io::h5::File f = io::h5::File::open(path);
  const io::h5::Group& root = f.root();
  check_format(root, kCheckpointFormat);
  Checkpoint c;
  c.provenance = read_provenance(root);
  core::DynamicState& d = c.dynamic;
  d.step = root.integer_attribute("step");
  d.time = root.number_attribute("time");
  d.force_rebuild = root.integer_attribute("force_rebuild") != 0;
  d.setup_done = root.integer_attribute("setup_done") != 0;
  c.wall_seconds = root.number_attribute("wall_seconds");
  if (d.step < 0 || !std::isfinite(d.time)) bad(path, "invalid step or time");
  c.particles = read_particles(root.group("particles"), true);
  const std::size_t n = c.particles.size();
  d.prev_index = root.read<std::int32_t>("prev_index");
  if (d.prev_index.size() != n)
    bad(root.where("prev_index"),
        std::to_string(d.prev_index.size()) + " values for " + std::to_string(n) + " particles");
  {
    const io::h5::Group g = root.group("neighbors");
    auto& r = d.rows;
    r.offsets = g.read<std::int32_t>("offsets");
    r.j = g.read<std::int32_t>("j");
    r.s0 = g.read<double>("s0");
    r.s1 = g.read<double>("s1");
    r.s2 = g.read<double>("s2");
    for (int a = 0; a < 3; ++a)
      d.reference[static_cast<std::size_t>(a)] =
          g.read<double>(std::string("reference_") + "xyz"[a]);
    // the list must be a well-formed compressed row structure over the particles it was
    // built for, so that a damaged file cannot make the engine read out of bounds
    const std::size_t rows = r.rows();
    if (const auto defect = r.check()) bad(g.where(defect.dataset), defect.message);
    for (const auto& ref : d.reference)
      if (ref.size() != rows && !(ref.empty() && rows == 0))
        bad(g.where("reference_x"), "reference positions do not match the neighbour rows");
    // rows over other particles: grains were added or removed since the last build, and
    // the rebuild due next (force_rebuild) carries their history through prev_index
    if (d.setup_done && rows != n && !d.force_rebuild)
      bad(g.where(""), "neighbour rows do not match the particles");
    for (std::size_t i = 0; i < n; ++i)
      if (d.prev_index[i] < -1 ||
          (d.prev_index[i] >= 0 && static_cast<std::size_t>(d.prev_index[i]) >= rows))
        bad(root.where("prev_index"),
            "particle " + std::to_string(i) + " has an out-of-range previous index");
  }
  {
    const io::h5::Group g = root.group("walls");
    d.walls = read_walls(g);
    for (std::size_t w = 0; w < d.walls.size(); ++w) {
      auto v = g.read<double>("shear_" + std::to_string(w), n > 0 ? 3 : 0);
      if (v.size() != 3 * n)
        bad(g.where("shear_" + std::to_string(w)), "expected " + std::to_string(n) + " x 3");
      d.wall_shear.push_back(std::move(v));
    }
  }
  {
    const io::h5::Group g = root.group("depositor");
    c.depositor.inserted = g.integer_attribute("inserted");
    c.depositor.fills = g.integer_attribute("fills");
    c.depositor.next_id = g.integer_attribute("next_id");
    c.depositor.last_time = g.number_attribute("last_time");
    const auto bytes = g.read<std::uint8_t>("rng_state");
    c.depositor.rng.assign(bytes.begin(), bytes.end());
    // the text must parse back to a generator that prints the same text
    std::mt19937_64 probe;
    std::istringstream in(c.depositor.rng);
    in >> probe;
    std::ostringstream out;
    out << probe;
    if (!in || out.str() != c.depositor.rng)
      bad(g.where("rng_state"), "not a valid random-number generator state");
  }
  {
    const io::h5::Group g = root.group("progress");
    RunProgress& p = c.progress;
    p.stage = static_cast<int>(g.integer_attribute("stage"));
    p.lifting = g.integer_attribute("lifting") != 0;
    p.pouring_done = g.integer_attribute("pouring_done") != 0;
    p.level_time = g.number_attribute("level_time");
    p.level_count = g.integer_attribute("level_count");
    p.below_since = g.number_attribute("below_since");
    p.removed = g.integer_attribute("removed");
    // absent from the checkpoints written before it was counted (then none fell, or the
    // message will not say so)
    p.fallen = g.has_attribute("fallen") ? g.integer_attribute("fallen") : 0;
    p.finished = g.integer_attribute("finished") != 0;
    p.is_static = g.integer_attribute("is_static") != 0;
    // absent from the checkpoints written before a time limit could be raised (only
    // running realisations had checkpoints then)
    p.time_limited = g.has_attribute("time_limited") && g.integer_attribute("time_limited") != 0;
    // absent before a run could change the static criterion: the experiment file's, from
    // the start (RunProgress)
    if (g.has_attribute("static_energy")) {
      p.static_energy = g.string_attribute("static_energy");
      if (!is_static_energy_name(p.static_energy))
        bad(g.where(""),
            "static_energy '" + p.static_energy + "' is not " + static_energy_names_text());
      p.static_energy_since = g.number_attribute("static_energy_since");
    }
    p.message = g.string_attribute("message");
  }
  return c;
}

}  // namespace forceline::ensemble
