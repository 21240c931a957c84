#pragma once
// The steps of import_lammps (lammps_import.hpp), each a function of what it reads to what it
// makes, in the order the import runs them: lammps_import.cpp holds the atoms, gravity and
// the state, lammps_import_contacts.cpp the pairs, the walls and the force balance.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/particles.hpp"
#include "core/simulation.hpp"
#include "interop/lammps_command.hpp"
#include "interop/lammps_dump.hpp"
#include "interop/lammps_import.hpp"
#include "interop/lammps_script.hpp"

namespace forceline::interop::import_steps {

[[noreturn]] void fail(const std::string& file, const std::string& what);

// A script whose units, region walls or pair style the import cannot read is refused.
void check_script(const LammpsScript& s);

// The frame at `timestep` (the last one when not given), a `dump local` one or not.
const DumpFrame& pick_frame(const std::vector<DumpFrame>& frames, const std::string& file,
                            std::optional<std::int64_t> timestep, bool local);

// The particles of the atoms frame, sorted by id, frozen by type or by the script's group (by
// default that of fix freeze), flagged planar for a 2-D experiment.
core::Particles import_atoms(const DumpFrame& af, const std::string& atoms_path,
                             const LammpsImportOptions& opt, LammpsImportReport& rep);

// The magnitude of gravity along -z: the experiment's or the script's fix gravity, which must
// agree; 1 without either.
double import_gravity(const ensemble::Experiment* exp, const LammpsScript* script,
                      LammpsImportReport& rep);

// The contacts between particles of the contacts frame at the atoms frame's timestep: pairs
// that do not touch and pairs of two frozen particles are left out.
std::vector<core::Contact> pair_contacts(const core::Particles& p, const DumpFrame& af,
                                         const std::string& atoms_path,
                                         const std::string& contacts_path,
                                         const LammpsScript* script, LammpsImportReport& rep);

// One imported wall's origin: its fix and which side of it.
struct WallSource {
  const LammpsWallFix* fix;
  int axis;  // planes: 0 1 2; -1: zcylinder
  double position;
};

// The analytic walls of the script's fix wall/gran, lo before hi; with an experiment, they
// must be its walls, and take its names.
struct ImportedWalls {
  std::vector<core::Wall> walls;
  std::vector<WallSource> source;  // one per wall, pointing into the script's fixes
};
ImportedWalls import_walls(const ensemble::Experiment* exp, const LammpsScript* script,
                           const std::string& atoms_path);

// The particle-wall contacts of `fix wall/gran ... contacts` (f_ID[1..8] of the atoms
// frame), appended to `contacts`; a frozen particle's are left out.
void add_wall_contacts(const core::Particles& p, const DumpFrame& af, const std::string& atoms_path,
                       const LammpsScript* script, const ImportedWalls& walls,
                       std::vector<core::Contact>& contacts, LammpsImportReport& rep);

// The residual forces of the mobile particles: the dump's fx fy fz checked against the
// contacts and gravity (rep.force_mismatch), or rebuilt from them where the dump has none.
void balance_forces(core::Particles& p, const std::vector<core::Contact>& contacts,
                    const DumpFrame& af, double gravity, LammpsImportReport& rep);

}  // namespace forceline::interop::import_steps
