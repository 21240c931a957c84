#pragma once
// One realisation's DEM: particles, box, walls and the velocity-Verlet loop of LAMMPS
// `fix nve/sphere` (half kick, drift, neighbours, forces, half kick). The driver owns the
// neighbour list, periodic images, Newton's third law and the accumulation; the contact law
// is chosen once per force call. Results are bitwise reproducible for a fixed thread count.
#include <algorithm>
#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/box.hpp"
#include "core/cell_grid.hpp"
#include "core/contact_model.hpp"
#include "core/contact_record.hpp"
#include "core/kernel_isa.hpp"
#include "core/kinetic_energy.hpp"
#include "core/neighbor_list.hpp"
#include "core/pair_block.hpp"
#include "core/particles.hpp"
#include "core/simulation_state.hpp"
#include "core/timers.hpp"
#include "core/walls.hpp"

namespace forceline::core {

struct SimulationConfig {
  ContactParams contact;
  double dt = 1e-4;
  double skin = 0.1;                        // neighbour skin, in d_p
  std::array<double, 3> gravity{0, 0, -1};  // acceleration on mobile particles
  Box box;
  std::vector<Wall> walls;
  int threads = 1;           // OpenMP threads inside this realisation
  double max_overlap = 0.1;  // blow-up guard: largest overlap allowed, in d_p
  // Off only to measure what the overlap guard costs (bench/dem_bench --guard); the check
  // for non-finite positions at every neighbour build stays on (the cell grid needs it).
  bool guard = true;
  // Which build of the pair force loop runs (core/kernel_isa.hpp): automatic picks the
  // avx512 one where the CPU has AVX-512 (unless FORCELINE_KERNEL=generic), else the
  // generic one. Every choice gives the same bits.
  KernelIsa kernel = KernelIsa::automatic;
  // The wall pass visits, per wall, only the particles within R + skin of it at the last
  // neighbour build while the wall stays put; false tests every particle against every wall
  // at every step (the same bits: tests/core/test_neighbors.cpp).
  bool wall_candidates = true;
};

// A NaN or a runaway overlap: the message names step, particle and cause.
class SimulationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Simulation {
 public:
  Simulation(SimulationConfig config, Particles particles);

  // Neighbour build and a force evaluation without history update (LAMMPS' setup).
  void setup();
  void step();
  void run(std::int64_t steps);

  Particles& particles() { return p_; }
  const Particles& particles() const { return p_; }
  const SimulationConfig& config() const { return cfg_; }
  // The pair loop this simulation runs (config().kernel resolved: never automatic).
  KernelIsa kernel_isa() const { return kernel_; }
  std::vector<Wall>& walls() { return cfg_.walls; }
  std::int64_t step_count() const { return st_.step; }
  double time() const { return st_.time; }
  void set_clock(std::int64_t step, double time) {
    st_.step = step;
    st_.time = time;
  }
  const PhaseTimers& timers() const { return diag_.timers; }
  PhaseTimers& timers() { return diag_.timers; }
  const NeighborRows& neighbors() const { return st_.nlist.rows(); }
  std::int64_t rebuild_count() const { return diag_.rebuilds; }

  // Translational plus rotational kinetic energy of the mobile particles (translational
  // only if asked: LAMMPS' `compute ke`).
  double kinetic_energy(bool translational_only = false) const {
    return mobile_kinetic_energy(p_, translational_only);
  }
  // The same split for particle i: {translational, rotational} (I = 2/5 m r^2).
  static std::array<double, 2> kinetic_energy(const Particles& p, std::size_t i) {
    return particle_kinetic_energy(p, i);
  }
  std::size_t mobile_count() const { return core::mobile_count(p_); }
  // Force exerted by wall w on the grains at the last force evaluation.
  const std::array<double, 3>& wall_force(std::size_t w) const { return diag_.wall_force[w]; }
  // How many particles wall w's pass visited at the last force evaluation (n where it
  // visited all: a moving wall, a recording evaluation, or wall_candidates off).
  std::size_t wall_visits(std::size_t w) const { return diag_.wall_visits.at(w); }
  // Largest overlap (pairs and walls) at the last force evaluation, in d_p (0 with the
  // guard off).
  double max_overlap() const { return std::max(diag_.max_overlap, diag_.max_wall_overlap); }

  // Particles were appended to particles() (or their positions reset): they join the
  // neighbour list at the next step, with no contact history.
  void particles_added();
  // Removes the particles with keep[i] == 0, keeping the history of the others.
  void remove_particles(const std::vector<unsigned char>& keep);

  // The next force evaluation also records the contact network (read with contacts()).
  void record_contacts_next() { ws_.record = true; }
  const std::vector<Contact>& contacts() const { return diag_.contacts; }
  // Evaluates forces now (no history update) and records the network: for a state read
  // from a file or at the end of a run. The particle forces become those of this
  // evaluation (consistent with the contacts); the shear history is left untouched.
  void evaluate_contacts();

  // Checkpoints: the state beyond the particles, and a simulation continued from it.
  SimulationState export_state() const;
  Simulation(SimulationConfig config, Particles particles, const SimulationState& state);

  // Per-wall shear history (s0, s1, s2 per particle): restore_shear_history sets it.
  struct WallHistory {
    std::vector<double> s0, s1, s2;
  };
  std::vector<WallHistory>& wall_history() { return st_.wall_hist; }
  NeighborList& neighbor_list() { return st_.nlist; }
  // Reference positions of the last neighbour build (the rebuild test uses them).
  std::array<std::vector<double>, 3>& reference_positions() { return st_.reference; }

 private:
  void rebuild();
  bool needs_rebuild() const;
  void compute_forces(bool update_history);
  template <ContactLaw Law, bool Record>
  void pair_forces(bool update_history);
  void pack_particles(std::size_t begin, std::size_t end);
  // the walls' forces, with gravity and the 2-D constraint in the same pass
  template <ContactLaw Law, bool Record>
  void wall_forces(bool update_history);
  void build_wall_candidates();
  void body_forces(std::size_t begin, std::size_t end);
  void planar_constraint(std::size_t begin, std::size_t end);
  void initial_integrate();
  void final_integrate();
  void check_guard() const;

  // (a) What a checkpoint holds beyond the particles, in the form the step reads it
  // (SimulationState is its form in a file: export_state and the restoring constructor
  // convert). The walls themselves, as they move, are cfg_.walls.
  struct State {
    NeighborList nlist;                            // its rows: the pairs and their shear history
    std::vector<WallHistory> wall_hist;            // per wall
    std::array<std::vector<double>, 3> reference;  // positions at the last build
    std::vector<std::int32_t> prev_index;          // row at the last build (-1: inserted since)
    std::int64_t step = 0;
    double time = 0.0;
    bool force_rebuild = true;
    bool setup_done = false;
  };

  // What each thread writes at every wall contact, on a cache line of its own: two threads
  // adding to one line would pass it between their cores at every contact.
  struct alignas(64) WallSums : std::array<double, 3> {};
  struct alignas(64) WallMax {
    double overlap = 0.0;
    std::int32_t particle = -1, wall = -1;
  };
  // Per wall, the mobile particles that can touch it before the next neighbour build (within
  // R + skin of it at the last build's positions) and the wall as it was when they were
  // found; the wall pass visits only those while the wall has not moved. Built at the first
  // force evaluation after a build (or a restart), ascending in index.
  struct WallCandidates {
    Wall surface;
    std::vector<std::int32_t> index;
  };
  // (b) The per-step workspace: buffers kept from step to step so that the loop does not
  // allocate, rebuilt from the state whenever needed (never checkpointed).
  struct Workspace {
    CellGrid grid;
    double cell_cut = 0.0;
    std::vector<std::int32_t> order_scratch;
    std::vector<unsigned char> scratch;
    std::vector<std::vector<double>> thread_buf;  // per-thread force/torque beyond its rows
    std::vector<char> moved;  // per thread: a particle moved past half the skin (drift)
    std::vector<ThreadPairBlock> pair_blocks;  // per-thread block of touching pairs
    std::vector<PackedPosition> packed_pos;    // the force loop's copy of x, y, z, R
    std::vector<PackedMotion> packed_motion;   // and of v, omega, m, frozen
    std::vector<double> thread_max_ov;         // per-thread largest overlap
    std::vector<WallSums> wall_partial;        // per wall and thread, force sums
    std::vector<const std::vector<std::int32_t>*> wall_pass_index;  // per wall, candidates
    std::vector<WallMax> wall_max;  // per thread, the largest wall overlap and where
    std::vector<WallCandidates> wall_near;
    bool wall_near_valid = false;
    bool record = false;  // the next force evaluation records the contacts
  };

  // (c) What the last force evaluation measured and the run's statistics.
  struct Diagnostics {
    PhaseTimers timers;
    std::int64_t rebuilds = 0;
    std::vector<Contact> contacts;  // recorded by the last recording evaluation
    std::vector<std::array<double, 3>> wall_force;
    std::vector<std::size_t> wall_visits;
    double max_overlap = 0.0;  // pairs
    double max_wall_overlap = 0.0;
    std::int32_t max_wall_particle = -1, max_wall = -1;
  };

  SimulationConfig cfg_;
  KernelIsa kernel_ = KernelIsa::generic;
  IntegratorLoops loops_;  // the integrator's loops of that build
  Particles p_;
  State st_;
  Workspace ws_;
  Diagnostics diag_;
};

}  // namespace forceline::core
