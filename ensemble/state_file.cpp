#include "ensemble/state_file.hpp"

#include "ensemble/file_sections.hpp"

#include <cmath>
#include <csignal>
#include <filesystem>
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
// Tripwire: a field added to core::Contact must be added to the state writer and reader
// below (and to docs/FORMATS.md).
static_assert(sizeof(core::Contact) == 96, "core::Contact changed: update ensemble/state_file.cpp");

namespace {

using namespace detail;  // the sections both formats share (ensemble/file_sections.hpp)

const char* kStateFormat = "forceline-state";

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

}  // namespace

// Closes (writes) a file built in memory; the "fill" stage pauses with half of it on disk.
void detail::close_pausing(io::h5::File& f, const std::string& tmp) {
  f.close([&] { io::fill_pause_point(tmp); });
}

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

}  // namespace forceline::ensemble
