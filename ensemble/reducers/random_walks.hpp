#pragma once
// Biased random walks on a static contact network (paper section 2.2, SPEC section 5): from
// particle i a walk steps to a contact j below with probability p_ij = |f_ij| / sum_k |f_ik|
// (k over the contacts below i). The expectation of the weight each contact carries is exact
// by one top-down sweep; Monte-Carlo walks give the same in the mean and also the paths, from
// which drift and diffusivity follow.
#include <cstdint>
#include <vector>

#include "ensemble/reducers/network.hpp"

namespace forceline::ensemble::reducers {

struct WalkGraph {
  // down edges of particle i: [offsets[i], offsets[i+1]); target -1 = a wall
  std::vector<std::int32_t> offsets, contact, target;
  std::vector<double> p;
  std::vector<double> weight;       // w_i = m_i g for mobile particles, 0 for frozen ones
  std::vector<std::int32_t> order;  // mobile particles by decreasing height (ties by index)
};

WalkGraph build_walk_graph(const ContactNetwork& n, const NetworkOptions& opt);

struct SweepResult {
  std::vector<double> load;            // L_i: weight arriving at i from above
  std::vector<double> carried;         // F per contact (0 where not a down edge)
  std::vector<double> wall_load;       // weight arriving at each analytic wall
  double frozen_load = 0;              // weight arriving at frozen particles (sum of their L)
  double stranded = 0;                 // weight of walks that end with no contact below
  std::size_t stranded_particles = 0;  // mobile particles with no contact below
  double weight = 0;                   // total weight of the mobile particles
  // boundary + stranded - weight, relative to the weight (round-off only)
  double conservation_error() const;
};

// L_i = sum_j (L_j + w_j) p_ji over contacts j above i; F_ij = (L_i + w_i) p_ij. O(contacts).
SweepResult exact_sweep(const ContactNetwork& n, const WalkGraph& g);

struct Walks {
  std::vector<std::int32_t> start;      // start particle of each walk
  std::vector<std::int64_t> offsets;    // walk w's vertices: [offsets[w], offsets[w+1])
  std::vector<double> x, y, z;          // vertices: particle centres, last may be a wall point
  std::vector<std::int32_t> contact;    // contact taken to reach each vertex (-1 for the start)
  std::vector<unsigned char> stranded;  // per walk: ended on a particle with nothing below
  std::size_t walks() const { return start.size(); }
};

// `per_start` walks from each particle in `starts`, seeded (splitmix64 streams per walk, so
// the result does not depend on the order or threading of the walks).
Walks monte_carlo_walks(const ContactNetwork& n, const WalkGraph& g,
                        const std::vector<std::int32_t>& starts, int per_start, std::uint64_t seed);

}  // namespace forceline::ensemble::reducers
