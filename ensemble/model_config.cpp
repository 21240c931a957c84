#include "ensemble/model_config.hpp"

#include <cmath>
#include <sstream>

namespace forceline::ensemble {

namespace {

int read_axis(io::JsonReader& r, const std::string& key, const std::string& fallback) {
  const std::string a = r.choice(key, {"x", "y", "z"}, fallback);
  return a == "x" ? 0 : a == "y" ? 1 : 2;
}

// Every key not given takes core::ContactParams{}'s value; kt that of the kn read.
core::ContactParams read_contact(io::JsonReader& r) {
  const core::ContactParams d{};
  core::ContactParams p;
  const std::string law =
      r.choice("law", {"hooke", "hertz"}, d.law == core::ContactLaw::hertz ? "hertz" : "hooke");
  p.law = law == "hertz" ? core::ContactLaw::hertz : core::ContactLaw::hooke;
  p.kn = r.positive("kn", d.kn);
  p.kt = r.positive("kt", core::default_kt(p.kn));  // LAMMPS' NULL
  p.gamma_n = r.non_negative("gamma_n", d.gamma_n);
  p.gamma_t = r.non_negative("gamma_t", d.gamma_t);
  p.mu = r.non_negative("mu", d.mu);
  p.rescale_history = r.boolean("rescale_history", d.rescale_history);
  r.finish();
  return p;
}

}  // namespace

core::SimulationConfig read_simulation_config(io::JsonReader& r) {
  core::SimulationConfig c;
  if (r.has("contact")) {
    io::JsonReader cr = r.object("contact");
    c.contact = read_contact(cr);
  }  // absent: Silbert 2001 defaults
  c.dt = r.positive("dt", 1e-4);
  c.skin = r.non_negative("skin", 0.1);
  const auto g = r.numbers("gravity", 3, {0, 0, -1});
  c.gravity = {g[0], g[1], g[2]};
  c.threads = static_cast<int>(r.integer("threads", 1));
  if (c.threads < 1) r.fail("threads", "must be >= 1");
  c.max_overlap = r.positive("max_overlap", 0.1);
  {
    io::JsonReader b = r.object("box");
    const auto lo = b.numbers("lo", 3), hi = b.numbers("hi", 3);
    std::vector<double> per(3, 0);
    if (b.has("periodic")) {
      const auto& pj = b.json().at("periodic");
      if (!pj.is_array() || pj.size() != 3) b.fail("periodic", "expected an array of 3 booleans");
      for (std::size_t a = 0; a < 3; ++a) {
        if (!pj[a].is_boolean()) b.fail("periodic/" + std::to_string(a), "expected true or false");
        per[a] = pj[a].get<bool>();
      }
    }
    b.mark_read("periodic");
    for (std::size_t a = 0; a < 3; ++a) {
      if (!(hi[a] > lo[a]))
        b.fail("hi", "hi must exceed lo on every axis (axis " + std::string(1, "xyz"[a]) + ")");
      c.box.lo[a] = lo[a];
      c.box.hi[a] = hi[a];
      c.box.periodic[a] = per[a] != 0;
    }
    b.finish();
  }
  if (r.has("walls")) {
    for (io::JsonReader w : r.array_of_objects("walls")) {
      core::Wall wall;
      const std::string kind = w.choice("type", {"plane", "cylinder"}, "plane");
      wall.name = w.string("name", kind);
      wall.mu = w.non_negative("mu", c.contact.mu);
      wall.velocity = w.number("velocity", 0.0);
      if (kind == "plane") {
        wall.kind = core::WallKind::plane;
        wall.axis = read_axis(w, "axis", "z");
        wall.position = w.number("position");
        if (c.box.periodic[static_cast<std::size_t>(wall.axis)])
          w.fail("axis", "a plane wall normal to a periodic axis");
      } else {
        wall.kind = core::WallKind::cylinder;
        const auto centre = w.numbers("centre", 2, {0, 0});
        wall.cx = centre[0];
        wall.cy = centre[1];
        wall.radius = w.positive("radius");
        wall.zlo = w.number("zlo", wall.zlo);
        wall.zhi = w.number("zhi", wall.zhi);
        if (!(wall.zhi > wall.zlo)) w.fail("zhi", "must exceed zlo");
      }
      w.finish();
      c.walls.push_back(wall);
    }
  }
  return c;
}

void validate_time_step(const core::SimulationConfig& c, double min_mass, const std::string& file,
                        double min_steps) {
  const double tc = core::contact_time(c.contact, 0.5 * min_mass);
  if (c.contact.law == core::ContactLaw::hooke && c.dt > tc / min_steps) {
    std::ostringstream m;
    m << file << ": /dt: time step " << c.dt << " resolves the contact time " << tc
      << " of the lightest pair with only " << tc / c.dt << " steps (need >= " << min_steps
      << "; use dt <= " << tc / min_steps << ")";
    throw io::ConfigError(m.str());
  }
}

}  // namespace forceline::ensemble
