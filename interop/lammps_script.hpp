#pragma once
// What a LAMMPS input script (or the log.lammps that echoes it) says about a granular packing,
// as far as importing its dumps needs it: the keywords of `compute property/local` and
// `compute pair/local` (a dump local header names only c_ID[k]), the walls of `fix wall/gran`
// and whether they write `contacts`, the group of `fix freeze`, `fix gravity`, groups given by
// type or id, the granular pair style, `units` and `timestep`. Lines are read as LAMMPS reads
// them ('#' comments, '&' continuations); every other command is ignored, and so is a line
// that uses a variable ('$'): log.lammps echoes such a line again with the value put in.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "interop/lammps_contact_line.hpp"

namespace forceline::interop {

struct LammpsCompute {
  std::string id, group, style;       // style: property/local, pair/local, ...
  std::vector<std::string> keywords;  // output columns in order (options like cutoff left out)
  int line = 0;
};

struct LammpsWallFix {
  std::string id, group;
  LammpsGranParams params;
  std::string wallstyle;         // xplane, yplane, zplane or zcylinder
  std::optional<double> lo, hi;  // planes: NULL leaves a side out
  double radius = 0;             // zcylinder (axis through x = y = 0)
  bool contacts = false;         // the `contacts` keyword: per-atom f_ID[1..8]
  bool moving = false;           // wiggle or shear
  int line = 0;
};

struct LammpsGroupCommand {
  std::string name, style;  // style: type, id, region, ...
  std::vector<std::string> args;
  int line = 0;
};

struct LammpsScript {
  std::string file;
  std::string units = "lj";
  std::vector<LammpsCompute> computes;     // the last definition of each ID
  std::vector<LammpsWallFix> walls;        // fix wall/gran, in script order
  std::vector<std::string> region_walls;   // fix wall/gran/region IDs (not importable)
  std::vector<LammpsGroupCommand> groups;  // every group command, in order
  std::string freeze_group;                // group of `fix freeze` ("" if none)
  int freeze_line = 0;
  std::optional<double> gravity;         // magnitude of fix gravity (along -z)
  std::string pair_style;                // e.g. gran/hooke/history
  std::optional<LammpsGranParams> pair;  // its parameters where it is a gran/* style
  std::optional<double> timestep;
  std::vector<int> skipped_variable_lines;  // lines left out because they use '$'

  const LammpsCompute* compute(const std::string& id) const;
  // Whether the atom (id, type) is in group `name` (type and id styles, with A:B and A:B:C
  // sequences and the <, <=, >, >=, ==, !=, <> forms); throws naming the file and line for
  // any other style, or when the group is never defined.
  bool in_group(const std::string& name, std::int64_t id, int type) const;
};

// Throws std::runtime_error naming the file and line of a command it cannot read.
LammpsScript parse_lammps_script(const std::string& text, const std::string& file);
LammpsScript read_lammps_script(const std::string& path);

}  // namespace forceline::interop
