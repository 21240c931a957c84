#pragma once
// The sections that forceline's state files and checkpoints share (docs/FORMATS.md): the
// provenance and format attributes, the particle arrays and the walls, written and read with
// the same validation in both. For ensemble/state_file.cpp and ensemble/checkpoint_file.cpp.
#include <string>
#include <vector>

#include "core/particles.hpp"
#include "core/walls.hpp"
#include "ensemble/state_file.hpp"
#include "io/hdf5_file.hpp"

namespace forceline::ensemble::detail {

// Throws io::h5::Error "where: what".
[[noreturn]] void bad(const std::string& where, const std::string& what);

void write_provenance(io::h5::Group& g, const Provenance& p, const char* format);
// Format and schema version first, so a foreign or newer file is named as such.
void check_format(const io::h5::Group& g, const char* format);
Provenance read_provenance(const io::h5::Group& g);

// The particle fields (core::Particles::for_each_field), all or the checkpointed ones only;
// the reader fills the others with zeros.
void write_particles(io::h5::Group g, const core::Particles& p, bool checkpointed_only);
core::Particles read_particles(const io::h5::Group& g, bool checkpointed_only);

void write_walls(io::h5::Group& g, const std::vector<core::Wall>& walls);
std::vector<core::Wall> read_walls(const io::h5::Group& g);

// Closes (writes) a file built in memory inside io::write_atomically's fill; the crash test's
// "fill" stage pauses there with half of it on disk (state_file.cpp).
void close_pausing(io::h5::File& f, const std::string& tmp);

}  // namespace forceline::ensemble::detail
