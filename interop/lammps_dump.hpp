#pragma once
// LAMMPS `dump custom` (atoms) and `dump local` (entries: contacts) text files: read (columns
// found by the header, not by position) and write (atoms: id type x y z vx vy vz omegax omegay
// omegaz radius mass fx fy fz tqx tqy tqz; contacts: the keywords of `compute property/local
// patom1 patom2` and `compute pair/local dist fx fy fz p1 p2 p3 p4`; 17 significant digits),
// so a state made in LAMMPS can be continued or analysed here and a state made here opens
// in OVITO. docs/LAMMPS_IMPORT.md says what the contact columns mean.
#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "core/box.hpp"
#include "core/particles.hpp"
#include "core/simulation.hpp"

namespace forceline::interop {

struct DumpFrame {
  std::int64_t timestep = 0;
  bool local = false;  // a `dump local` frame (ENTRIES) rather than atoms
  core::Box box;
  std::vector<std::string> columns;
  std::vector<std::vector<double>> values;  // values[column][atom or entry]

  std::size_t atoms() const { return values.empty() ? 0 : values[0].size(); }
  std::size_t rows() const { return atoms(); }
  // Index of a column, or -1.
  int column(const std::string& name) const;
  // The column's values; throws naming the file and the column when absent.
  const std::vector<double>& require(const std::string& name, const std::string& file) const;
};

// Reads every frame of a dump file, `dump custom` (ITEM: ATOMS) or `dump local` (ITEM:
// ENTRIES); throws std::runtime_error naming the file and line.
std::vector<DumpFrame> read_dump(const std::string& path);

// Particles of one frame. Needs id, x y z and radius; type, velocities, omega, mass, forces
// and torques are optional (mass defaults to the solid density 6/pi in reduced units:
// m = d^3). Atoms of `frozen_types` are flagged frozen. Sorted by id.
core::Particles particles_from_frame(const DumpFrame& f, const std::string& file,
                                     const std::vector<int>& frozen_types = {});

// Per-atom columns written after the standard ones: name and one value per particle (in
// the particles' order).
struct ExtraColumn {
  std::string name;
  std::vector<double> values;
};

// Writes one frame of the particles in id order.
void write_dump(std::ostream& out, const core::Particles& p, const core::Box& box,
                std::int64_t timestep, const std::vector<ExtraColumn>& extra = {});
void write_dump_file(const std::string& path, const core::Particles& p, const core::Box& box,
                     std::int64_t timestep, const std::vector<ExtraColumn>& extra = {});

// Writes the particle-particle contacts (j >= 0) as one `dump local` frame with the columns
// patom1 patom2 dist fx fy fz p1 p2 p3 p4: the ids, |r_i - r_j|, the normal force on i and
// the tangential force on i and its magnitude, what LAMMPS' gran/* pair styles give
// (docs/LAMMPS_IMPORT.md). Wall contacts are per-atom columns of the atoms dump instead.
void write_contact_dump(std::ostream& out, const core::Particles& p,
                        const std::vector<core::Contact>& contacts, const core::Box& box,
                        std::int64_t timestep);
void write_contact_dump_file(const std::string& path, const core::Particles& p,
                             const std::vector<core::Contact>& contacts, const core::Box& box,
                             std::int64_t timestep);

}  // namespace forceline::interop
