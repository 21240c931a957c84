#pragma once
// An experiment: one geometry and deposition protocol of the paper (SPEC sections 3-4),
// read from a JSON file (every key in docs/CONFIG.md). Protocols are staged: deposit ->
// static, then optional stages (lift the peripheral tube until it has left the grains ->
// static); RealisationRunner (realisation_runner.hpp) runs one realisation of it.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/bumpy_wall.hpp"
#include "core/deletion.hpp"
#include "core/depositor.hpp"
#include "core/simulation.hpp"
#include "core/static_state.hpp"
#include "io/json_reader.hpp"

namespace forceline::ensemble {

// The container, as "geometry" names it: what the analysis bins by (a pile's and a
// cylindrical silo's axis) and the form of the drift the closure fits (eqs. 2.7-2.9); a bed
// is a box with a base and nothing else.
enum class Geometry { pile, silo, cylindrical_silo, bed };
// The JSON spelling: "pile", "silo", "cylindrical_silo", "bed".
const char* to_string(Geometry g);
// The geometry spelt `name`, if there is one.
std::optional<Geometry> parse_geometry(const std::string& name);
// Every spelling, in the order of the enum (the choices read_experiment offers).
const std::vector<std::string>& geometry_names();

struct BumpyBase {
  double top = 0.0;                       // reference plane: the spheres' tops
  double x0 = 0, x1 = 0, y0 = 0, y1 = 0;  // rectangle covered
  double disk_radius = 0;                 // > 0: a disk about the axis instead
  double diameter = 1.0;
};
struct BumpySideWall {
  double inner = 0;  // reference plane x = inner (the spheres' inner surface)
  int side = 1;      // +1: wall on the right (spheres at x > inner); -1 on the left
  double y0 = 0, y1 = 0, z0 = 0, z1 = 0;
  double diameter = 1.0;
};
struct LiftStage {
  std::string wall;       // name of a cylinder wall
  double velocity = 0.8;  // sqrt(g d_p)
};

struct Experiment {
  std::string file;  // where it was read from (for messages)
  std::string name;
  Geometry geometry = Geometry::bed;
  nlohmann::json source;  // the JSON as read, stored with every state
  double scale = 1.0;     // geometric scale relative to the paper's case
  bool planar = false;    // 2-D monolayer in y = 0
  std::uint64_t seed = 1;
  core::SimulationConfig model;
  std::optional<BumpyBase> base;
  std::vector<BumpySideWall> side_walls;
  core::DepositionSpec deposition;
  std::optional<core::DeletionRule> deletion;
  // stop pouring when the retained count grows by less than `level_growth` over `level_window`
  double level_window = 0, level_growth = 0.01;
  double level_start = 0;        // no level-off test before this time
  double check_interval = 0.01;  // time between insertion/deletion/static checks
  double static_threshold = core::kStaticThreshold, static_window = core::kStaticWindow;
  // the energy the static test reads: translational plus rotational (SPEC, the default), or
  // translational only ("stop": {"energy": "translational"}, LAMMPS' `compute ke`), for
  // which a grain spinning in place about its contact normals (an undamped mode of the
  // law: docs/DEPOSITION.md) does not hold the state open
  bool static_translational_only = false;
  // ... as the experiment file says it, whatever a run's --stop-energy makes of the above
  bool file_translational_only = false;
  double max_time = 1000.0;
  std::vector<LiftStage> lifts;
  // analysis axis / centre (piles and cylindrical silos: the z axis through (cx, cy))
  double axis_x = 0, axis_y = 0;
  // snapshots during the run (optional "snapshots": {"every": dt} or {"times": [t, ...]}),
  // taken at the first check point at or after each time; used by `forceline run`
  double snapshot_every = 0;
  std::vector<double> snapshot_times;
};

Experiment read_experiment(const std::string& path);
Experiment read_experiment(const nlohmann::json& j, const std::string& path);

// "translational" or "total": the energy a static test reads.
const char* static_energy_name(bool translational_only);
// The static tests' names, "total" first: what "stop": {"energy"}, --stop-energy and a
// checkpoint's static_energy may say; and them as "total or translational", for messages.
const std::vector<std::string>& static_energy_names();
bool is_static_energy_name(const std::string& name);
std::string static_energy_names_text();

// Seed of realisation k: splitmix64 of (experiment seed, k), documented in docs/CONFIG.md
// so realisation k can be rerun alone.
std::uint64_t realisation_seed(std::uint64_t experiment_seed, std::int64_t k);

// The frozen bodies of an experiment (bumpy base and side walls).
core::Particles initial_particles(const Experiment& e, std::int64_t& next_id);

}  // namespace forceline::ensemble
