#include "interop/lammps_import.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include "interop/lammps_dump.hpp"
#include "interop/lammps_import_steps.hpp"

namespace forceline::interop {

namespace import_steps {

void fail(const std::string& file, const std::string& what) {
  throw std::runtime_error(file + ": " + what);
}

void check_script(const LammpsScript& s) {
  if (s.units != "lj")
    fail(s.file, "units " + s.units +
                     ": forceline reads lengths in d_p, masses in m_p and g = 1 "
                     "(units lj with those choices)");
  if (!s.region_walls.empty())
    fail(s.file, "fix " + s.region_walls[0] +
                     " wall/gran/region: region walls cannot be imported (their contacts "
                     "have no per-atom output); use fix wall/gran or bumpy walls");
  const std::string& ps = s.pair_style;
  if (!ps.empty() && ps.rfind("gran/", 0) != 0 && ps != "granular")
    fail(s.file, "pair_style " + ps +
                     ": compute pair/local's fx fy fz p1 p2 p3 are the normal and "
                     "tangential contact forces only for the granular pair styles");
}

const DumpFrame& pick_frame(const std::vector<DumpFrame>& frames, const std::string& file,
                            std::optional<std::int64_t> timestep, bool local) {
  if (frames.empty()) fail(file, "no frame in the dump");
  const DumpFrame* f = nullptr;
  if (!timestep) {
    f = &frames.back();
  } else {
    for (const auto& g : frames)
      if (g.timestep == *timestep) f = &g;
    if (!f) {
      std::string have;
      for (std::size_t k = 0; k < frames.size() && k < 8; ++k)
        have += (k ? ", " : "") + std::to_string(frames[k].timestep);
      if (frames.size() > 8) have += ", ...";
      fail(file,
           "no frame at timestep " + std::to_string(*timestep) + " (its frames: " + have + ")");
    }
  }
  if (f->local != local)
    fail(file, local ? "is a dump of atoms (ITEM: ATOMS), expected a `dump local` of the contacts "
                       "(ITEM: ENTRIES)"
                     : "is a `dump local` (ITEM: ENTRIES), expected a `dump custom` of the atoms "
                       "(ITEM: ATOMS)");
  return *f;
}

namespace {

// The atoms of the frozen group (opt.frozen_group, or the script's fix freeze where no
// frozen types are given) flagged frozen.
void freeze_group(core::Particles& p, const DumpFrame& af, const std::string& atoms_path,
                  const LammpsImportOptions& opt, LammpsImportReport& rep) {
  const LammpsScript* script = opt.script;
  std::string group = opt.frozen_group;
  if (group.empty() && opt.frozen_types.empty() && script) group = script->freeze_group;
  if (group.empty()) return;
  if (!script)
    throw std::invalid_argument("frozen group '" + group +
                                "' needs the LAMMPS input that defines it (--lammps-input)");
  const bool has_type = af.column("type") >= 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (script->in_group(group, p.id[i], has_type ? p.type[i] : 0)) p.flags[i] |= core::kFrozen;
  rep.notes.push_back("frozen: the atoms of group " + group +
                      (opt.frozen_group.empty() ? " (fix freeze)" : ""));
  if (!has_type)
    for (const auto& g : script->groups)
      if (g.name == group && g.style == "type")
        fail(atoms_path, "dump has no column 'type' (group " + group + " is given by type)");
}

}  // namespace

core::Particles import_atoms(const DumpFrame& af, const std::string& atoms_path,
                             const LammpsImportOptions& opt, LammpsImportReport& rep) {
  if (!opt.frozen_types.empty() && !opt.frozen_group.empty())
    throw std::invalid_argument("give frozen particles by type or by group, not both");
  if (!opt.frozen_types.empty() && af.column("type") < 0)
    fail(atoms_path, "dump has no column 'type' (needed to find the frozen types)");
  core::Particles p = particles_from_frame(af, atoms_path, opt.frozen_types);
  const std::size_t n = p.size();
  rep.atoms = n;
  freeze_group(p, af, atoms_path, opt, rep);
  for (std::size_t i = 0; i < n; ++i) rep.frozen += p.frozen(i);
  if (rep.frozen == 0)
    rep.notes.push_back("no frozen particles: only analytic walls can carry the load");
  for (std::size_t i = 1; i < n; ++i)
    if (p.id[i] == p.id[i - 1])
      fail(atoms_path, "atom id " + std::to_string(p.id[i]) + " appears twice");
  if (opt.experiment && opt.experiment->planar) {
    for (std::size_t i = 0; i < n; ++i) {
      if (std::fabs(p.y[i]) > 1e-9)
        fail(atoms_path, "the experiment is 2-D (a monolayer in y = 0) but atom id " +
                             std::to_string(p.id[i]) + " has y = " + exact_number(p.y[i]) +
                             " (a LAMMPS `dimension 2` run lies in x-y: not supported)");
      p.flags[i] |= core::kPlanar;
    }
  }
  return p;
}

double import_gravity(const ensemble::Experiment* exp, const LammpsScript* script,
                      LammpsImportReport& rep) {
  double gravity = 1.0;
  std::optional<double> g_exp;
  if (exp) {
    const auto& g = exp->model.gravity;
    if (g[0] != 0 || g[1] != 0 || !(g[2] < 0))
      fail(exp->file, "gravity must be along -z to import a LAMMPS state");
    g_exp = -g[2];
  }
  // a LAMMPS run without fix gravity has none
  std::optional<double> g_lmp;
  if (script) g_lmp = script->gravity ? *script->gravity : 0.0;
  if (g_exp && g_lmp && std::fabs(*g_exp - *g_lmp) > 1e-12 * *g_exp)
    fail(exp->file,
         "gravity " + exact_number(*g_exp) + " differs from " +
             (script->gravity ? "fix gravity " + exact_number(*g_lmp) : "no fix gravity") + " in " +
             script->file);
  if (g_exp)
    gravity = *g_exp;
  else if (g_lmp)
    gravity = *g_lmp;
  else
    rep.notes.push_back("gravity taken as 1 along -z (no experiment, no LAMMPS input)");
  if (gravity == 0)
    rep.notes.push_back("no gravity (no fix gravity in " + script->file +
                        "): the weight balances need it");
  return gravity;
}

}  // namespace import_steps

namespace {

using namespace import_steps;

// Whether the packing is static (SPEC section 2: kinetic energy per mobile grain below the
// threshold, here of one snapshot), and the state's message saying where it came from.
bool static_verdict(const core::Particles& p, const DumpFrame& af, const std::string& atoms_path,
                    const std::string& contacts_path, const LammpsImportOptions& opt,
                    LammpsImportReport& rep, std::string& message) {
  const bool has_v = af.column("vx") >= 0 && af.column("vy") >= 0 && af.column("vz") >= 0;
  const std::size_t mobile = core::mobile_count(p);
  const double threshold = opt.static_threshold ? *opt.static_threshold
                           : opt.experiment     ? opt.experiment->static_threshold
                                                : core::kStaticThreshold;
  bool is_static = false;
  std::ostringstream msg;
  msg << "imported from LAMMPS (" << atoms_path << ", " << contacts_path << ", timestep "
      << af.timestep << "): ";
  if (has_v) {
    const double ke = core::mobile_kinetic_energy(p);
    rep.ke_per_grain = mobile ? ke / static_cast<double>(mobile) : 0.0;
    is_static = rep.ke_per_grain < threshold;
    msg << "kinetic energy per mobile grain " << rep.ke_per_grain << " (threshold " << threshold
        << ", one snapshot: no window)";
  } else {
    is_static = opt.assume_static;
    msg << "no velocities in the dump: "
        << (opt.assume_static ? "assumed static" : "not known static");
  }
  if (af.column("omegax") < 0 && has_v) msg << "; no omega in the dump (taken as 0)";
  message = msg.str();
  return is_static;
}

// The static state in forceline's schema, in canonical order.
ensemble::ParticleState assemble_state(core::Particles p, std::vector<core::Contact> contacts,
                                       std::vector<core::Wall> walls, const DumpFrame& af,
                                       const LammpsImportOptions& opt, double gravity,
                                       bool is_static, std::string message) {
  const ensemble::Experiment* exp = opt.experiment;
  const auto mobile = static_cast<std::int64_t>(core::mobile_count(p));
  ensemble::ParticleState st;
  st.is_static = is_static;
  st.kind = "state";
  if (exp) {
    st.provenance.experiment = exp->source;
  } else {
    st.provenance.experiment = {{"name", "lammps_import"}, {"gravity", {0.0, 0.0, -gravity}}};
  }
  st.provenance.realisation = opt.realisation;
  st.particles = std::move(p);
  st.contacts = std::move(contacts);
  st.walls = std::move(walls);
  st.wall_forces.assign(st.walls.size(), {0, 0, 0});
  for (const auto& c : st.contacts)
    if (c.j < 0)
      for (int a = 0; a < 3; ++a)
        st.wall_forces[static_cast<std::size_t>(c.wall)][static_cast<std::size_t>(a)] +=
            a == 0   ? c.fnx + c.ftx
            : a == 1 ? c.fny + c.fty
                     : c.fnz + c.ftz;
  st.box = af.box;
  st.planar = exp && exp->planar;
  st.step = af.timestep;
  const LammpsScript* script = opt.script;
  const double dt = script && script->timestep ? *script->timestep : exp ? exp->model.dt : 0.0;
  st.time = static_cast<double>(af.timestep) * dt;
  st.message = std::move(message);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  st.record.retained = mobile;
  st.record.inserted = mobile;
  st.record.steps = af.timestep;
  st.record.contacts = static_cast<std::int64_t>(st.contacts.size());
  st.record.packing_fraction = st.record.angle_of_repose = nan;
  st.record.coordination = st.record.coordination_no_rattlers = st.record.rattler_fraction = nan;
  st.record.phase_timers = "(imported from LAMMPS)";
  canonical_order(st);
  return st;
}

}  // namespace

ensemble::ParticleState import_lammps(const std::string& atoms_path,
                                      const std::string& contacts_path,
                                      const LammpsImportOptions& opt, LammpsImportReport* report) {
  LammpsImportReport local_report;
  LammpsImportReport& rep = report ? *report : local_report;
  rep = LammpsImportReport{};
  if (opt.script) check_script(*opt.script);
  const auto atom_frames = read_dump(atoms_path);
  const DumpFrame& af = pick_frame(atom_frames, atoms_path, opt.timestep, false);
  rep.timestep = af.timestep;
  core::Particles p = import_atoms(af, atoms_path, opt, rep);
  const double gravity = import_gravity(opt.experiment, opt.script, rep);
  std::vector<core::Contact> contacts =
      pair_contacts(p, af, atoms_path, contacts_path, opt.script, rep);
  ImportedWalls walls = import_walls(opt.experiment, opt.script, atoms_path);
  add_wall_contacts(p, af, atoms_path, opt.script, walls, contacts, rep);
  balance_forces(p, contacts, af, gravity, rep);
  std::string message;
  const bool is_static = static_verdict(p, af, atoms_path, contacts_path, opt, rep, message);
  return assemble_state(std::move(p), std::move(contacts), std::move(walls.walls), af, opt, gravity,
                        is_static, std::move(message));
}

void canonical_order(ensemble::ParticleState& s) {
  auto& p = s.particles;
  const std::size_t n = p.size();
  std::vector<std::int32_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](auto a, auto b) {
    return p.id[static_cast<std::size_t>(a)] < p.id[static_cast<std::size_t>(b)];
  });
  std::vector<std::int32_t> new_index(n);
  for (std::size_t k = 0; k < n; ++k)
    new_index[static_cast<std::size_t>(order[k])] = static_cast<std::int32_t>(k);
  std::vector<unsigned char> scratch;
  p.permute(order, scratch);
  for (auto& c : s.contacts) {
    c.i = new_index[static_cast<std::size_t>(c.i)];
    if (c.j >= 0) c.j = new_index[static_cast<std::size_t>(c.j)];
  }
  std::stable_sort(s.contacts.begin(), s.contacts.end(),
                   [](const core::Contact& a, const core::Contact& b) {
                     const bool wa = a.j < 0, wb = b.j < 0;
                     if (wa != wb) return wb;  // pairs first
                     if (a.i != b.i) return a.i < b.i;
                     return wa ? a.wall < b.wall : a.j < b.j;
                   });
}

}  // namespace forceline::interop
