#pragma once
// LAMMPS `dump custom` text files: read (columns found by the header, not by position) and
// write (id type x y z vx vy vz omegax omegay omegaz radius mass fx fy fz tqx tqy tqz, with
// 17 significant digits), so a state made in LAMMPS can be continued here and a state made
// here opens in OVITO.
#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "core/box.hpp"
#include "core/particles.hpp"

namespace forceline::core {

struct DumpFrame {
  std::int64_t timestep = 0;
  Box box;
  std::vector<std::string> columns;
  std::vector<std::vector<double>> values;  // values[column][atom]

  std::size_t atoms() const { return values.empty() ? 0 : values[0].size(); }
  // Index of a column, or -1.
  int column(const std::string& name) const;
  // The column's values; throws naming the file and the column when absent.
  const std::vector<double>& require(const std::string& name, const std::string& file) const;
};

// Reads every frame of a dump file; throws std::runtime_error naming the file and line.
std::vector<DumpFrame> read_dump(const std::string& path);

// Particles of one frame. Needs id, x y z and radius; type, velocities, omega and mass are
// optional (mass defaults to the solid density 6/pi in reduced units: m = d^3).
// Atoms of `frozen_types` are flagged frozen. Sorted by id.
Particles particles_from_frame(const DumpFrame& f, const std::string& file,
                               const std::vector<int>& frozen_types = {});

// Writes one frame of the particles in id order.
void write_dump(std::ostream& out, const Particles& p, const Box& box, std::int64_t timestep);
void write_dump_file(const std::string& path, const Particles& p, const Box& box,
                     std::int64_t timestep);

}  // namespace forceline::core
