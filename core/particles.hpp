#pragma once
// Particles as a structure of arrays. Every field is declared once, in
// FORCELINE_PARTICLE_FIELDS; resize, permutation (reorder by cell, deletion), and the
// checkpoint/state writers iterate that list, so a new field is one line.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace forceline::core {

// Bits of Particles::flags.
enum ParticleFlag : std::uint32_t {
  kFrozen = 1u << 0,  // never moves, receives contact forces (bumpy walls, measuring base)
  kPlanar = 1u << 1,  // 2-D mode: held in the plane y = 0 (y, v_y, w_x, w_z stay 0)
};

// X(type, name, checkpointed): checkpointed fields are the state needed to continue a run
// bitwise; forces and torques are recomputed (they are also written for analysis).
#define FORCELINE_PARTICLE_FIELDS(X) \
  X(double, x, true)                 \
  X(double, y, true)                 \
  X(double, z, true)                 \
  X(double, vx, true)                \
  X(double, vy, true)                \
  X(double, vz, true)                \
  X(double, wx, true)                \
  X(double, wy, true)                \
  X(double, wz, true)                \
  X(double, fx, true)                \
  X(double, fy, true)                \
  X(double, fz, true)                \
  X(double, tx, true)                \
  X(double, ty, true)                \
  X(double, tz, true)                \
  X(double, radius, true)            \
  X(double, mass, true)              \
  X(double, release_time, true)      \
  X(std::int64_t, id, true)          \
  X(std::int32_t, type, true)        \
  X(std::uint32_t, flags, true)

struct Particles {
#define FORCELINE_DECLARE_FIELD(T, name, ckpt) std::vector<T> name;
  FORCELINE_PARTICLE_FIELDS(FORCELINE_DECLARE_FIELD)
#undef FORCELINE_DECLARE_FIELD

  std::size_t size() const {
    return x.size();
  }

  // Calls f(name, vector&, checkpointed) for every field, in declaration order.
  template <class F>
  void for_each_field(F&& f) {
#define FORCELINE_VISIT_FIELD(T, name, ckpt) f(#name, name, ckpt);
    FORCELINE_PARTICLE_FIELDS(FORCELINE_VISIT_FIELD)
#undef FORCELINE_VISIT_FIELD
  }
  template <class F>
  void for_each_field(F&& f) const {
#define FORCELINE_VISIT_FIELD(T, name, ckpt) f(#name, name, ckpt);
    FORCELINE_PARTICLE_FIELDS(FORCELINE_VISIT_FIELD)
#undef FORCELINE_VISIT_FIELD
  }

  void resize(std::size_t n) {
    for_each_field([n](const char*, auto& v, bool) { v.resize(n); });
  }
  void reserve(std::size_t n) {
    for_each_field([n](const char*, auto& v, bool) { v.reserve(n); });
  }

  // Appends one sphere at rest; mass from the solid density (m = rho_s pi d^3 / 6).
  std::size_t add(std::int64_t pid, double px, double py, double pz, double r, double m,
                  std::int32_t ptype = 1, std::uint32_t pflags = 0) {
    const std::size_t i = size();
    resize(i + 1);
    x[i] = px;
    y[i] = py;
    z[i] = pz;
    radius[i] = r;
    mass[i] = m;
    id[i] = pid;
    type[i] = ptype;
    flags[i] = pflags;
    release_time[i] = 0.0;
    return i;
  }

  bool frozen(std::size_t i) const {
    return flags[i] & kFrozen;
  }

  // New order: element k of every field becomes old element order[k]. `scratch` is a
  // reusable buffer so the step loop does not allocate.
  void permute(std::span<const std::int32_t> order, std::vector<unsigned char>& scratch);

  std::size_t bytes_per_particle() const {
    std::size_t b = 0;
    for_each_field([&b](const char*, const auto& v, bool) { b += sizeof(v[0]); });
    return b;
  }
};

// Reorders one array by `order` (new[k] = old[order[k]]) through a byte scratch buffer.
template <class T>
void permute_array(std::vector<T>& v, std::span<const std::int32_t> order,
                   std::vector<unsigned char>& scratch) {
  const std::size_t n = order.size();
  if (scratch.size() < n * sizeof(T)) scratch.resize(n * sizeof(T));
  T* tmp = reinterpret_cast<T*>(scratch.data());
  for (std::size_t k = 0; k < n; ++k) tmp[k] = v[static_cast<std::size_t>(order[k])];
  v.resize(n);
  for (std::size_t k = 0; k < n; ++k) v[k] = tmp[k];
}

inline void Particles::permute(std::span<const std::int32_t> order,
                               std::vector<unsigned char>& scratch) {
  for_each_field([&](const char*, auto& v, bool) { permute_array(v, order, scratch); });
}

}  // namespace forceline::core
