#pragma once
// What a checkpoint holds beyond the particle arrays: everything a run needs to continue
// bitwise identically. The fields are declared once, in for_each_field, in the order a
// checkpoint file holds them (docs/FORMATS.md); the checkpoint writer and reader
// (ensemble/checkpoint_file.cpp) iterate that list, so a new field is one line there.
#include <array>
#include <cstdint>
#include <vector>

#include "core/neighbor_list.hpp"
#include "core/walls.hpp"

namespace forceline::core {

struct SimulationState {
  // the neighbour list with its shear history (live and image are derived on restore)
  NeighborRows rows;
  // positions at the last neighbour build (the rebuild test reads them)
  std::array<std::vector<double>, 3> reference;
  // per particle, its row in `rows` (-1: inserted since the last build)
  std::vector<std::int32_t> prev_index;
  std::vector<Wall> walls;                      // as they have moved
  std::vector<std::vector<double>> wall_shear;  // per wall: s0, s1, s2 interleaved per particle
  std::int64_t step = 0;
  double time = 0.0;
  bool force_rebuild = true;
  bool setup_done = false;

  // Calls, in the file's order:
  //   f.attribute(name, scalar&)                  the clock and flags (root attributes)
  //   f.per_particle(group, name, vector&)        one value per particle ("" is the root group)
  //   f.dataset(group, name, vector&)             the neighbour list's arrays
  //   f.walls(group, walls&)                      the walls' geometry and motion
  //   f.per_wall(group, prefix, vectors&, cols)   one table per wall, `cols` per particle
  template <class F>
  void for_each_field(F&& f) {
    visit(*this, f);
  }
  template <class F>
  void for_each_field(F&& f) const {
    visit(*this, f);
  }

 private:
  template <class Self, class F>
  static void visit(Self& s, F& f) {
    f.attribute("step", s.step);
    f.attribute("time", s.time);
    f.attribute("force_rebuild", s.force_rebuild);
    f.attribute("setup_done", s.setup_done);
    f.per_particle("", "prev_index", s.prev_index);
    f.dataset("neighbors", "offsets", s.rows.offsets);
    f.dataset("neighbors", "j", s.rows.j);
    f.dataset("neighbors", "s0", s.rows.s0);
    f.dataset("neighbors", "s1", s.rows.s1);
    f.dataset("neighbors", "s2", s.rows.s2);
    f.dataset("neighbors", "reference_x", s.reference[0]);
    f.dataset("neighbors", "reference_y", s.reference[1]);
    f.dataset("neighbors", "reference_z", s.reference[2]);
    f.walls("walls", s.walls);
    f.per_wall("walls", "shear_", s.wall_shear, 3);
  }
};

}  // namespace forceline::core
