#pragma once
// A static state made in LAMMPS, imported into forceline's static-state schema (ParticleState,
// docs/FORMATS.md) so that `forceline analyse` reads it as one of its own; and the inverse, a
// state written as LAMMPS dumps. The inputs are a `dump custom` of the atoms and a `dump local`
// of the contacts (`compute property/local patom1 patom2` and `compute pair/local dist fx fy fz
// p1 p2 p3 p4` of a gran/* pair style: fx fy fz is the normal force on patom1, p1 p2 p3 the
// tangential force on it, p4 its magnitude), plus the per-atom `contacts` of `fix wall/gran`
// for analytic walls. Columns are found by the dump headers; LAMMPS names compute and fix
// columns c_ID[k] / f_ID[k], which the input script resolves. docs/LAMMPS_IMPORT.md has the
// LAMMPS lines that write both dumps.
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "ensemble/experiment.hpp"
#include "ensemble/state_file.hpp"
#include "interop/lammps_script.hpp"

namespace forceline::interop {

struct LammpsImportOptions {
  std::vector<int> frozen_types;         // atoms of these types are frozen
  std::string frozen_group;              // or the atoms of this group of the script
  const LammpsScript* script = nullptr;  // resolves c_ID[k] and f_ID[k]; walls, gravity, freeze
  const ensemble::Experiment* experiment =
      nullptr;                             // geometry, dimension, gravity, static threshold
  std::optional<std::int64_t> timestep;    // the frame (default: the atoms dump's last)
  std::optional<double> static_threshold;  // KE per mobile grain (default: experiment's, 1e-10)
  bool assume_static = false;              // a dump without velocities counts as static
  std::int64_t realisation = 0;
};

struct LammpsImportReport {
  std::int64_t timestep = 0;
  std::size_t atoms = 0, frozen = 0;
  std::size_t rows = 0;                  // entries of the contact frame
  std::size_t pairs = 0;                 // touching pairs kept
  std::size_t not_touching = 0;          // dropped: |r_i - r_j| >= R_i + R_j
  std::size_t frozen_pairs = 0;          // dropped: both frozen (never contacts, SPEC 3)
  std::size_t wall_contacts = 0;         // kept
  std::size_t frozen_wall_contacts = 0;  // dropped: a frozen atom on a wall
  double ke_per_grain = std::numeric_limits<double>::quiet_NaN();  // NaN without velocities
  bool has_forces = false;                                         // the atoms dump has fx fy fz
  // Largest |sum of contact forces + m g - f| over mobile atoms and components, relative to
  // the mean normal contact force: ~1e-15 for a consistent snapshot (docs/LAMMPS_IMPORT.md).
  double force_mismatch = 0;
  std::vector<std::string> notes;  // what the verb prints
};

// Throws std::runtime_error naming the file and the problem for bad input.
ensemble::ParticleState import_lammps(const std::string& atoms_path,
                                      const std::string& contacts_path,
                                      const LammpsImportOptions& opt,
                                      LammpsImportReport* report = nullptr);

// Particles in id order, pair contacts by (id_i, id_j), then wall contacts by (id, wall): the
// same packing gives the same state whatever order LAMMPS listed it in (the Monte-Carlo walks
// follow the order of particles and contacts).
void canonical_order(ensemble::ParticleState& s);

}  // namespace forceline::interop
