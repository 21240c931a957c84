#include "ensemble/experiment.hpp"

#include <algorithm>
#include <cmath>

#include "ensemble/model_config.hpp"

namespace forceline::ensemble {

namespace {

std::pair<double, double> read_range(io::JsonReader& r, const std::string& key) {
  const auto v = r.numbers(key, 2);
  if (!(v[1] > v[0])) r.fail(key, "expected [lo, hi] with hi > lo");
  return {v[0], v[1]};
}

std::pair<double, double> read_range(io::JsonReader& r, const std::string& key,
                                     std::pair<double, double> fallback) {
  if (!r.has(key)) {
    r.mark_read(key);
    return fallback;
  }
  return read_range(r, key);
}

core::Region read_region(io::JsonReader& r, bool planar) {
  core::Region g;
  const std::string shape = r.choice("shape", {"cuboid", "cylinder", "annulus"}, "cuboid");
  const auto z = read_range(r, "z");
  g.lo[2] = z.first;
  g.hi[2] = z.second;
  if (shape == "cuboid") {
    g.shape = core::RegionShape::cuboid;
    const auto x = read_range(r, "x");
    const auto y = planar ? read_range(r, "y", {-0.5, 0.5}) : read_range(r, "y");
    g.lo[0] = x.first;
    g.hi[0] = x.second;
    g.lo[1] = y.first;
    g.hi[1] = y.second;
  } else {
    if (planar) r.fail("shape", "a 2-D experiment deposits from a thin cuboid");
    g.shape = shape == "cylinder" ? core::RegionShape::cylinder : core::RegionShape::annulus;
    const auto c = r.numbers("centre", 2, {0, 0});
    g.cx = c[0];
    g.cy = c[1];
    g.r_out = r.positive("radius");
    if (g.shape == core::RegionShape::annulus) {
      g.r_in = r.positive("inner_radius");
      if (!(g.r_in < g.r_out)) r.fail("inner_radius", "must be smaller than radius");
    } else {
      r.mark_read("inner_radius");
      if (r.has("inner_radius")) r.fail("inner_radius", "only an annulus has an inner radius");
    }
    g.lo[0] = g.cx - g.r_out;
    g.hi[0] = g.cx + g.r_out;
    g.lo[1] = g.cy - g.r_out;
    g.hi[1] = g.cy + g.r_out;
  }
  r.finish();
  return g;
}

bool inside_box(const core::Box& b, const double lo[3], const double hi[3]) {
  for (std::size_t a = 0; a < 3; ++a) {
    if (b.periodic[a]) continue;  // a periodic axis wraps
    if (lo[a] < b.lo[a] - 1e-9 || hi[a] > b.hi[a] + 1e-9) return false;
  }
  return true;
}

// The walls must not coincide and planes must lie in the box.
void check_walls(io::JsonReader& r, const core::SimulationConfig& model) {
  const auto& walls = model.walls;
  for (std::size_t a = 0; a < walls.size(); ++a) {
    const auto& w = walls[a];
    if (w.kind == core::WallKind::plane) {
      const auto ax = static_cast<std::size_t>(w.axis);
      if (w.position < model.box.lo[ax] || w.position > model.box.hi[ax])
        r.fail("walls/" + std::to_string(a) + "/position", "plane wall outside the box");
    }
    for (std::size_t b = a + 1; b < walls.size(); ++b) {
      const auto& u = walls[b];
      const bool same_plane = w.kind == core::WallKind::plane && u.kind == core::WallKind::plane &&
                              w.axis == u.axis && std::fabs(w.position - u.position) < 1.0;
      const bool same_cyl = w.kind == core::WallKind::cylinder &&
                            u.kind == core::WallKind::cylinder &&
                            std::fabs(w.radius - u.radius) < 1.0 && w.cx == u.cx && w.cy == u.cy;
      if (same_plane || same_cyl)
        r.fail("walls/" + std::to_string(b),
               "overlaps wall " + std::to_string(a) + " (closer than one diameter)");
    }
  }
}

// "name" to "model": what the experiment is and the model it runs.
void read_header(io::JsonReader& r, Experiment& e) {
  e.name = r.string("name", "experiment");
  e.geometry = *parse_geometry(r.choice("geometry", geometry_names(), "bed"));
  e.scale = r.positive("scale", 1.0);
  const std::int64_t dim = r.integer("dimension", 3);
  if (dim != 2 && dim != 3) r.fail("dimension", "must be 2 or 3");
  e.planar = dim == 2;
  const std::int64_t seed = r.integer("seed", 1);
  if (seed < 0) r.fail("seed", "must be >= 0");
  e.seed = static_cast<std::uint64_t>(seed);
  e.model = read_simulation_config(r);
  if (e.planar) {
    if (e.model.box.periodic[1]) r.fail("box", "a 2-D experiment cannot be periodic in y");
    if (!(e.model.box.lo[1] <= -0.6 && e.model.box.hi[1] >= 0.6))
      r.fail("box",
             "a 2-D experiment's box must contain the plane y = 0 with room for the grains (y from "
             "<= -0.6 to >= 0.6)");
  }
  check_walls(r, e.model);
}

BumpyBase read_bumpy_base(io::JsonReader b, const core::Box& box) {
  BumpyBase base;
  base.top = b.number("top", 0.0);
  base.diameter = b.positive("diameter", 1.0);
  base.disk_radius = b.non_negative("disk_radius", 0.0);
  const auto x = read_range(b, "x", {box.lo[0], box.hi[0]});
  const auto y = read_range(b, "y", {box.lo[1], box.hi[1]});
  base.x0 = x.first;
  base.x1 = x.second;
  base.y0 = y.first;
  base.y1 = y.second;
  if (base.top - base.diameter < box.lo[2]) b.fail("top", "the base's spheres reach below the box");
  b.finish();
  return base;
}

BumpySideWall read_bumpy_side_wall(io::JsonReader w, const core::Box& box) {
  BumpySideWall s;
  s.inner = w.number("inner");
  const std::int64_t side = w.integer("side");
  if (side != 1 && side != -1) w.fail("side", "must be +1 (wall on the right) or -1 (on the left)");
  s.side = static_cast<int>(side);
  s.diameter = w.positive("diameter", 1.0);
  const auto y = read_range(w, "y", {box.lo[1], box.hi[1]});
  const auto z = read_range(w, "z");
  s.y0 = y.first;
  s.y1 = y.second;
  s.z0 = z.first;
  s.z1 = z.second;
  w.finish();
  return s;
}

// "deposition": the region, the grains and, for piles, when pouring levels off.
void read_deposition(io::JsonReader d, Experiment& e) {
  io::JsonReader reg = d.object("region");
  e.deposition.region = read_region(reg, e.planar);
  e.deposition.planar = e.planar;
  e.deposition.solid_fraction = d.positive("solid_fraction");
  if (e.deposition.solid_fraction > 0.5)
    d.fail("solid_fraction", "random placement cannot exceed ~0.5 (2-D: ~0.5 area fraction)");
  const auto dm = d.numbers("diameter", 2, {0.8, 1.2});
  if (!(dm[0] > 0) || dm[1] < dm[0])
    d.fail("diameter", "expected [dmin, dmax] with 0 < dmin <= dmax");
  e.deposition.d_min = dm[0];
  e.deposition.d_max = dm[1];
  e.deposition.count = d.integer("count");
  if (e.deposition.count < 1) d.fail("count", "must be >= 1");
  if (d.has("level_off")) {
    io::JsonReader l = d.object("level_off");
    e.level_window = l.positive("window");
    e.level_growth = l.positive("growth", 0.01);
    e.level_start = l.non_negative("start", 0.0);
    l.finish();
  }
  d.finish();
  const auto& g = e.deposition.region;
  if (!inside_box(e.model.box, g.lo.data(), g.hi.data()))
    d.fail("region", "the deposition region is not inside the box");
}

core::DeletionRule read_deletion(io::JsonReader d) {
  core::DeletionRule rule;
  if (d.has("radius")) {
    rule.radial = true;
    rule.radius = d.positive("radius");
  } else {
    d.mark_read("radius");
  }
  const auto c = d.numbers("centre", 2, {0, 0});
  rule.cx = c[0];
  rule.cy = c[1];
  rule.z_below = d.number("z_below", -1e300);
  d.finish();
  return rule;
}

// "stop": the static test (SPEC section 2) and the time limit.
void read_stop(io::JsonReader s, Experiment& e) {
  e.static_threshold = s.positive("threshold", core::kStaticThreshold);
  e.static_window = s.positive("window", core::kStaticWindow);
  e.max_time = s.positive("max_time", 1000.0);
  e.static_translational_only = s.choice("energy", static_energy_names(),
                                         static_energy_name(false)) == static_energy_name(true);
  e.file_translational_only = e.static_translational_only;
  e.check_interval = s.positive("check_interval", 0.01);
  if (e.check_interval < e.model.dt) s.fail("check_interval", "must be at least one time step");
  s.finish();
}

// One of "stages": {"lift": {...}}, a cylinder wall with a finite rim.
LiftStage read_stage(io::JsonReader st, const std::vector<core::Wall>& walls) {
  io::JsonReader l = st.object("lift");
  LiftStage lift;
  lift.wall = l.string("wall");
  lift.velocity = l.positive("velocity", 0.8);
  const auto it = std::find_if(walls.begin(), walls.end(),
                               [&](const core::Wall& w) { return w.name == lift.wall; });
  if (it == walls.end() || it->kind != core::WallKind::cylinder)
    l.fail("wall", "no cylinder wall named '" + lift.wall + "'");
  if (!std::isfinite(it->zlo)) l.fail("wall", "the lifted tube needs a finite zlo (its rim)");
  l.finish();
  st.finish();
  return lift;
}

// "snapshots": {"every": dt} or {"times": [t, ...]}.
void read_snapshots(io::JsonReader s, Experiment& e) {
  if (s.has("every") == s.has("times")) s.fail("give either 'every' or 'times'");
  if (s.has("every")) {
    e.snapshot_every = s.positive("every");
  } else {
    s.mark_read("times");
    const auto& t = s.json().at("times");
    if (!t.is_array() || t.empty()) s.fail("times", "expected a non-empty array of times");
    for (const auto& v : t) {
      if (!v.is_number()) s.fail("times", "expected numbers");
      const double x = v.get<double>();
      if (!(x >= 0) || (!e.snapshot_times.empty() && !(x > e.snapshot_times.back())))
        s.fail("times", "times must be >= 0 and increasing");
      e.snapshot_times.push_back(x);
    }
  }
  s.finish();
}

}  // namespace

const char* to_string(Geometry g) {
  switch (g) {
    case Geometry::pile:
      return "pile";
    case Geometry::silo:
      return "silo";
    case Geometry::cylindrical_silo:
      return "cylindrical_silo";
    case Geometry::bed:
      return "bed";
  }
  return "?";
}

const std::vector<std::string>& geometry_names() {
  static const std::vector<std::string> names{to_string(Geometry::pile), to_string(Geometry::silo),
                                              to_string(Geometry::cylindrical_silo),
                                              to_string(Geometry::bed)};
  return names;
}

std::optional<Geometry> parse_geometry(const std::string& name) {
  for (Geometry g : {Geometry::pile, Geometry::silo, Geometry::cylindrical_silo, Geometry::bed})
    if (name == to_string(g)) return g;
  return std::nullopt;
}

Experiment read_experiment(const std::string& path) {
  return read_experiment(io::load_json_file(path), path);
}

// The sections in the order they are read, which fixes which error a file with several
// gets.
Experiment read_experiment(const nlohmann::json& j, const std::string& path) {
  Experiment e;
  e.file = path;
  e.source = j;
  io::JsonReader r(j, path);
  read_header(r, e);
  if (r.has("bumpy_base")) e.base = read_bumpy_base(r.object("bumpy_base"), e.model.box);
  if (r.has("bumpy_side_walls"))
    for (io::JsonReader w : r.array_of_objects("bumpy_side_walls"))
      e.side_walls.push_back(read_bumpy_side_wall(w, e.model.box));
  read_deposition(r.object("deposition"), e);
  if (r.has("deletion")) e.deletion = read_deletion(r.object("deletion"));
  if (r.has("stop")) read_stop(r.object("stop"), e);
  if (r.has("stages"))
    for (io::JsonReader st : r.array_of_objects("stages"))
      e.lifts.push_back(read_stage(st, e.model.walls));
  if (r.has("snapshots")) read_snapshots(r.object("snapshots"), e);
  const auto axis = r.numbers("axis", 2, {0, 0});
  e.axis_x = axis[0];
  e.axis_y = axis[1];
  r.finish();
  validate_time_step(e.model, e.deposition.d_min * e.deposition.d_min * e.deposition.d_min, path);
  return e;
}

const char* static_energy_name(bool translational_only) {
  return translational_only ? "translational" : "total";
}

const std::vector<std::string>& static_energy_names() {
  static const std::vector<std::string> names{static_energy_name(false), static_energy_name(true)};
  return names;
}

bool is_static_energy_name(const std::string& name) {
  const auto& n = static_energy_names();
  return std::find(n.begin(), n.end(), name) != n.end();
}

std::string static_energy_names_text() {
  std::string s;
  for (const auto& n : static_energy_names()) s += (s.empty() ? "" : " or ") + n;
  return s;
}

std::uint64_t realisation_seed(std::uint64_t s, std::int64_t k) {
  // splitmix64 applied to seed * 2^32 + k: independent streams for every realisation
  std::uint64_t z = s * 0x100000000ull + static_cast<std::uint64_t>(k) + 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

core::Particles initial_particles(const Experiment& e, std::int64_t& next_id) {
  core::Particles p;
  // a lattice over the whole of a periodic y tiles the period (no seam where it wraps)
  const core::Box& box = e.model.box;
  const auto whole_period = [&](double y0, double y1) {
    return !e.planar && box.periodic[1] && y0 == box.lo[1] && y1 == box.hi[1];
  };
  if (e.base)
    core::add_bumpy_base(p, e.base->top, e.base->x0, e.base->x1, e.base->y0, e.base->y1,
                         e.base->disk_radius, e.planar, next_id, e.base->diameter, 2,
                         whole_period(e.base->y0, e.base->y1));
  for (const auto& w : e.side_walls)
    core::add_bumpy_side_wall(p, w.inner, w.side, w.y0, w.y1, w.z0, w.z1, e.planar, next_id,
                              w.diameter, 2, whole_period(w.y0, w.y1));
  return p;
}

}  // namespace forceline::ensemble
