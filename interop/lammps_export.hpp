#pragma once
// A forceline static state written as LAMMPS would have dumped it, the inverse of
// import_lammps (lammps_import.hpp): a state made here can be read by LAMMPS' tools and OVITO,
// and the import is tested on it.
#include <string>

#include "core/contact_model.hpp"
#include "ensemble/state_file.hpp"

namespace forceline::interop {

// The atoms dump (with f_WALL[1..8] per wall, as `fix wall/gran ... contacts` writes them),
// the contacts dump (patom1 patom2 dist fx fy fz p1 p2 p3 p4) and a LAMMPS input fragment with
// the commands those columns and the frozen particles come from (pair style, walls, freeze
// group, gravity), which import_lammps reads as the script.
void write_lammps_dumps(const ensemble::ParticleState& s, const core::ContactParams& model,
                        double gravity, const std::string& atoms_path,
                        const std::string& contacts_path, const std::string& script_path);

}  // namespace forceline::interop
