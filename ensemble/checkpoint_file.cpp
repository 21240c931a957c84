#include "ensemble/checkpoint_file.hpp"

#include <cmath>
#include <cstring>
#include <optional>
#include <random>
#include <sstream>
#include <type_traits>
#include <vector>

#include "core/depositor.hpp"
#include "ensemble/file_sections.hpp"
#include "io/atomic_write.hpp"
#include "io/hdf5_file.hpp"

namespace forceline::ensemble {

// Tripwire: a field added to RunProgress must be added to the checkpoint writer and reader
// below (and to docs/FORMATS.md), or a resumed run would silently lose it. The simulation's
// state is written and read through its field list (core::SimulationState::for_each_field),
// where a new member must be listed.
static_assert(sizeof(RunProgress) == 128,
              "RunProgress changed: update ensemble/checkpoint_file.cpp");
static_assert(sizeof(core::SimulationState) == 336,
              "core::SimulationState changed: list the new member in its for_each_field");

namespace {

using namespace detail;  // the sections both formats share (ensemble/file_sections.hpp)

const char* kCheckpointFormat = "forceline-checkpoint";

// Writes the fields of a core::SimulationState (for_each_field): its attributes, on the root
// group, or its datasets, each group created as its first field comes.
class StateWriter {
 public:
  StateWriter(io::h5::Group& root, bool attributes) : root_(root), attributes_(attributes) {}

  template <class T>
  void attribute(const char* name, const T& v) {
    if (attributes_) root_.set_attribute(name, v);
  }
  template <class T>
  void per_particle(const char* group, const char* name, const std::vector<T>& v) {
    dataset(group, name, v);
  }
  template <class T>
  void dataset(const char* group, const char* name, const std::vector<T>& v) {
    if (!attributes_) in(group).write(name, v);
  }
  void walls(const char* group, const std::vector<core::Wall>& w) {
    if (!attributes_) write_walls(in(group), w);
  }
  void per_wall(const char* group, const char* prefix, const std::vector<std::vector<double>>& v,
                std::size_t cols) {
    if (attributes_) return;
    io::h5::Group& g = in(group);
    for (std::size_t w = 0; w < v.size(); ++w) g.write(prefix + std::to_string(w), v[w], cols);
  }

 private:
  io::h5::Group& in(const char* group) {
    if (*group == '\0') return root_;
    if (name_ != group) {
      group_.reset();  // closed before the next is created
      group_.emplace(root_.create_group(group));
      name_ = group;
    }
    return *group_;
  }
  io::h5::Group& root_;
  bool attributes_;
  std::string name_;
  std::optional<io::h5::Group> group_;
};

// Reads the fields of a core::SimulationState: its attributes (group nullptr), or the
// datasets of one group ("" the root), checking each array whose length is known alone (one
// per particle, one table per wall); what depends on several (the neighbour list) is checked
// by the caller after the group's pass.
class StateReader {
 public:
  StateReader(const io::h5::Group& root, const char* group, std::size_t particles)
      : root_(root), only_(group), n_(particles) {
    if (only_ && *only_) group_.emplace(root.group(only_));
  }
  const io::h5::Group& group() const { return group_ ? *group_ : root_; }

  template <class T>
  void attribute(const char* name, T& v) {
    if (only_) return;
    if constexpr (std::is_same_v<T, bool>)
      v = root_.integer_attribute(name) != 0;
    else if constexpr (std::is_floating_point_v<T>)
      v = root_.number_attribute(name);
    else
      v = root_.integer_attribute(name);
  }
  template <class T>
  void per_particle(const char* g, const char* name, std::vector<T>& v) {
    if (skip(g)) return;
    v = group().template read<T>(name);
    if (v.size() != n_)
      bad(group().where(name),
          std::to_string(v.size()) + " values for " + std::to_string(n_) + " particles");
  }
  template <class T>
  void dataset(const char* g, const char* name, std::vector<T>& v) {
    if (!skip(g)) v = group().template read<T>(name);
  }
  void walls(const char* g, std::vector<core::Wall>& w) {
    if (!skip(g)) w = read_walls(group());
    walls_ = w.size();
  }
  void per_wall(const char* g, const char* prefix, std::vector<std::vector<double>>& v,
                std::size_t cols) {
    if (skip(g)) return;
    for (std::size_t w = 0; w < walls_; ++w) {
      const std::string name = prefix + std::to_string(w);
      auto x = group().read<double>(name, n_ > 0 ? cols : 0);
      if (x.size() != cols * n_)
        bad(group().where(name), "expected " + std::to_string(n_) + " x " + std::to_string(cols));
      v.push_back(std::move(x));
    }
  }

 private:
  bool skip(const char* g) const { return !only_ || std::strcmp(g, only_) != 0; }
  const io::h5::Group& root_;
  const char* only_;
  std::size_t n_;
  std::size_t walls_ = 0;
  std::optional<io::h5::Group> group_;
};

}  // namespace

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
    // the simulation's clock and flags, then the particles, then its arrays (the order of
    // the files written before the field list)
    c.dynamic.for_each_field(StateWriter(root, true));
    root.set_attribute("wall_seconds", c.wall_seconds);
    write_particles(root.create_group("particles"), c.particles, true);
    c.dynamic.for_each_field(StateWriter(root, false));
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
  core::SimulationState& d = c.dynamic;
  d.for_each_field(StateReader(root, nullptr, 0));
  c.wall_seconds = root.number_attribute("wall_seconds");
  if (d.step < 0 || !std::isfinite(d.time)) bad(path, "invalid step or time");
  c.particles = read_particles(root.group("particles"), true);
  const std::size_t n = c.particles.size();
  d.for_each_field(StateReader(root, "", n));  // prev_index, one per particle
  {
    StateReader neighbors(root, "neighbors", n);
    d.for_each_field(neighbors);
    const io::h5::Group& g = neighbors.group();
    const auto& r = d.rows;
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
  d.for_each_field(StateReader(root, "walls", n));  // the walls and their shear history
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
