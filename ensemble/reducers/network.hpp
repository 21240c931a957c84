#pragma once
// The contact-network view the reducers read (STYLE: reducers never touch the live
// simulation): particles and contacts of one static state, from forceline's own run
// (from_simulation), its state files or a LAMMPS import. Contacts carry the force on `a`;
// `b` is a particle index, or -1 for an analytic wall (then `wall` is its index).
#include <cstdint>
#include <string>
#include <vector>

#include "core/simulation.hpp"
#include "ensemble/state_file.hpp"

namespace forceline::ensemble::reducers {

struct ContactNetwork {
  // particles
  std::vector<std::int64_t> id;
  std::vector<double> x, y, z, radius, mass;
  std::vector<double> fz;             // total force z (m a_z incl. gravity) of mobile ones
  std::vector<double> vx, vy, vz;     // velocities (snapshots during deposition)
  std::vector<double> release_time;   // when the grain left the deposition region (< 0: not yet)
  std::vector<unsigned char> frozen;  // boundary particles (bumpy walls)
  // contacts
  std::vector<std::int32_t> a, b, wall;
  std::vector<double> nx, ny, nz;     // unit normal from b (or the wall) to a
  std::vector<double> fnx, fny, fnz;  // normal force on a
  std::vector<double> ftx, fty, ftz;  // tangential force on a
  std::vector<std::string> wall_names;
  double gravity = 1.0;  // |g|, along -z
  bool planar = false;

  std::size_t particles() const { return x.size(); }
  std::size_t contacts() const { return a.size(); }
  // Weight of the mobile particles.
  double weight() const;
};

// The network of particles and recorded contacts (the one place that builds the view).
ContactNetwork make_network(const core::Particles& p, const std::vector<core::Contact>& contacts,
                            const std::vector<core::Wall>& walls, double gravity, bool planar);

// The network of a simulation after Simulation::evaluate_contacts() (or a step that
// recorded contacts); residual forces fz are the particles' forces of that evaluation.
ContactNetwork from_simulation(const core::Simulation& sim);

// A state file's (or snapshot's) contact network, gravity from its experiment.
ContactNetwork network_from_state(const ParticleState& s);

// Which force defines the transition probabilities and the force-line vectors.
enum class ForceChoice { total, normal };

struct NetworkOptions {
  ForceChoice walk_force = ForceChoice::total;   // p_ij = |f_ij| / sum_k |f_ik| (SPEC 5)
  ForceChoice line_force = ForceChoice::normal;  // force lines: normal part by default
};

// Contact k seen from particle p (one of its two ends): is the partner below p? A particle
// partner is below when its centre is lower; a wall when its contact point is below p's
// centre (a floor always, a vertical wall never).
bool partner_below(const ContactNetwork& n, std::size_t k, std::size_t p);

// The force exerted on particle p by contact k (p is a or b), normal part or total.
void force_on(const ContactNetwork& n, std::size_t k, std::size_t p, ForceChoice which,
              double f[3]);

// For each particle, the contacts touching it (compressed rows).
struct Incidence {
  std::vector<std::int32_t> offsets, contacts;
};
Incidence incidence(const ContactNetwork& n);

// f_a of the force lines (paper fig. 1c): the resultant of the forces particle p exerts on its
// contacts below (minus the force they exert on p), normal part or total.
void force_below(const ContactNetwork& n, const Incidence& inc, std::size_t p, ForceChoice which,
                 double f[3]);

}  // namespace forceline::ensemble::reducers
