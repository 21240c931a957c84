#include "interop/lammps_import.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include "core/neighbor_list.hpp"
#include "interop/lammps_dump.hpp"

namespace forceline::interop {

namespace {

[[noreturn]] void fail(const std::string& file, const std::string& what) {
  throw std::runtime_error(file + ": " + what);
}

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

// The frame at `timestep` (the last one when not given).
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

// "c_ID[3]" -> ("c", "ID", 3); "c_ID" -> ("c", "ID", 0); anything else -> false.
bool split_reference(const std::string& h, char& kind, std::string& id, int& index) {
  if (h.size() < 3 || (h[0] != 'c' && h[0] != 'f') || h[1] != '_') return false;
  kind = h[0];
  const auto open = h.find('[');
  if (open == std::string::npos) {
    id = h.substr(2);
    index = 0;
    return !id.empty();
  }
  if (h.back() != ']') return false;
  id = h.substr(2, open - 2);
  try {
    std::size_t used = 0;
    index = std::stoi(h.substr(open + 1, h.size() - open - 2), &used);
    if (used != h.size() - open - 2) return false;
  } catch (const std::exception&) {
    return false;
  }
  return !id.empty() && index >= 1;
}

const char* kContactKeywords[] = {"patom1", "patom2", "dist", "fx", "fy",
                                  "fz",     "p1",     "p2",   "p3", "p4"};

bool is_contact_keyword(const std::string& k) {
  return std::find(std::begin(kContactKeywords), std::end(kContactKeywords), k) !=
         std::end(kContactKeywords);
}

std::string keyword_meaning(const std::string& k) {
  if (k == "patom1" || k == "patom2")
    return "atom id of the pair (compute property/local " + k + ")";
  if (k == "fx" || k == "fy" || k == "fz")
    return "normal force on patom1 (compute pair/local " + k + ")";
  if (k == "p1" || k == "p2" || k == "p3")
    return "tangential force on patom1 (compute pair/local " + k + " of a gran/* pair style)";
  return "compute pair/local " + k;
}

// For each header column of the contact frame, the compute keyword it holds ("" when it is
// none of the contact keywords).
std::vector<std::string> contact_keywords(const DumpFrame& f, const std::string& file,
                                          const LammpsScript* script) {
  std::vector<std::string> out;
  for (const auto& h : f.columns) {
    char kind = 0;
    std::string id;
    int index = 0;
    if (is_contact_keyword(h)) {
      out.push_back(h);
    } else if (split_reference(h, kind, id, index) && kind == 'c') {
      if (!script)
        fail(file, "column '" + h + "' is an output of compute " + id +
                       ": give the LAMMPS input that defines it (--lammps-input IN or log.lammps)");
      const LammpsCompute* c = script->compute(id);
      if (!c)
        fail(file, "column '" + h + "': no compute " + id + " in " + script->file +
                       (script->skipped_variable_lines.empty()
                            ? std::string()
                            : " (lines that use variables are left out: pass log.lammps)"));
      if (c->style != "property/local" && c->style != "pair/local")
        fail(file, "column '" + h + "': compute " + id + " is " + c->style + " (" + script->file +
                       ":" + std::to_string(c->line) + "), expected property/local or pair/local");
      const std::size_t k = index == 0 ? 1 : static_cast<std::size_t>(index);
      if ((index == 0 && c->keywords.size() != 1) || k > c->keywords.size())
        fail(file, "column '" + h + "' does not match compute " + id + " (" + script->file + ":" +
                       std::to_string(c->line) + ", " + std::to_string(c->keywords.size()) +
                       " values)");
      out.push_back(c->keywords[k - 1]);
    } else {
      out.push_back("");  // e.g. `index`: not used
    }
  }
  for (std::size_t a = 0; a < out.size(); ++a)
    for (std::size_t b = a + 1; b < out.size(); ++b)
      if (!out[a].empty() && out[a] == out[b])
        fail(file, "columns '" + f.columns[a] + "' and '" + f.columns[b] + "' both hold " + out[a]);
  return out;
}

// The column of keyword k; throws naming the file, the column and its meaning when missing.
const std::vector<double>* contact_column(const DumpFrame& f, const std::vector<std::string>& kw,
                                          const std::string& k, const std::string& file,
                                          bool required) {
  for (std::size_t c = 0; c < kw.size(); ++c)
    if (kw[c] == k) return &f.values[c];
  if (required)
    fail(file, "no column for '" + k + "' (" + keyword_meaning(k) +
                   "); the contacts dump needs patom1 patom2 fx fy fz p1 p2 p3");
  return nullptr;
}

// One imported wall: the fix it comes from and which side of it.
struct WallSource {
  const LammpsWallFix* fix;
  int axis;  // planes: 0 1 2; -1: zcylinder
  double position;
};

std::vector<core::Wall> walls_of_script(const LammpsScript& s, std::vector<WallSource>& src) {
  std::vector<core::Wall> walls;
  for (const auto& f : s.walls) {
    if (f.wallstyle == "zcylinder") {
      core::Wall w;
      w.kind = core::WallKind::cylinder;
      w.name = f.id;
      w.mu = f.params.mu;
      w.radius = f.radius;
      walls.push_back(w);
      src.push_back({&f, -1, f.radius});
      continue;
    }
    const int axis = f.wallstyle[0] - 'x';
    const bool both = f.lo && f.hi;
    for (int side = 0; side < 2; ++side) {
      const auto& pos = side == 0 ? f.lo : f.hi;
      if (!pos) continue;
      core::Wall w;
      w.kind = core::WallKind::plane;
      w.name = both ? f.id + (side == 0 ? "_lo" : "_hi") : f.id;
      w.mu = f.params.mu;
      w.axis = axis;
      w.position = *pos;
      walls.push_back(w);
      src.push_back({&f, axis, *pos});
    }
  }
  return walls;
}

bool same_wall(const core::Wall& a, const core::Wall& b) {
  const double tol = 1e-9;
  if (a.kind != b.kind) return false;
  if (a.kind == core::WallKind::plane)
    return a.axis == b.axis &&
           std::fabs(a.position - b.position) <= tol * (1 + std::fabs(a.position));
  return std::fabs(a.radius - b.radius) <= tol * (1 + a.radius) && std::fabs(a.cx) <= tol &&
         std::fabs(a.cy) <= tol && std::isinf(a.zlo) && std::isinf(a.zhi);
}

std::string describe(const core::Wall& w) {
  if (w.kind == core::WallKind::cylinder) return "cylinder of radius " + fmt(w.radius);
  return std::string("plane ") + "xyz"[w.axis] + " = " + fmt(w.position);
}

}  // namespace

ensemble::ParticleState import_lammps(const std::string& atoms_path,
                                      const std::string& contacts_path,
                                      const LammpsImportOptions& opt, LammpsImportReport* report) {
  LammpsImportReport local_report;
  LammpsImportReport& rep = report ? *report : local_report;
  rep = LammpsImportReport{};
  const LammpsScript* script = opt.script;
  const ensemble::Experiment* exp = opt.experiment;
  if (script) {
    if (script->units != "lj")
      fail(script->file, "units " + script->units +
                             ": forceline reads lengths in d_p, masses in m_p and g = 1 "
                             "(units lj with those choices)");
    if (!script->region_walls.empty())
      fail(script->file, "fix " + script->region_walls[0] +
                             " wall/gran/region: region walls cannot be imported (their contacts "
                             "have no per-atom output); use fix wall/gran or bumpy walls");
    const std::string& ps = script->pair_style;
    if (!ps.empty() && ps.rfind("gran/", 0) != 0 && ps != "granular")
      fail(script->file, "pair_style " + ps +
                             ": compute pair/local's fx fy fz p1 p2 p3 are the normal and "
                             "tangential contact forces only for the granular pair styles");
  }

  // ---- atoms ----
  const auto atom_frames = read_dump(atoms_path);
  const DumpFrame& af = pick_frame(atom_frames, atoms_path, opt.timestep, false);
  rep.timestep = af.timestep;
  if (!opt.frozen_types.empty() && !opt.frozen_group.empty())
    throw std::invalid_argument("give frozen particles by type or by group, not both");
  if (!opt.frozen_types.empty() && af.column("type") < 0)
    fail(atoms_path, "dump has no column 'type' (needed to find the frozen types)");
  core::Particles p = particles_from_frame(af, atoms_path, opt.frozen_types);
  const std::size_t n = p.size();
  rep.atoms = n;
  {
    std::string group = opt.frozen_group;
    if (group.empty() && opt.frozen_types.empty() && script) group = script->freeze_group;
    if (!group.empty()) {
      if (!script)
        throw std::invalid_argument("frozen group '" + group +
                                    "' needs the LAMMPS input that defines it (--lammps-input)");
      const bool has_type = af.column("type") >= 0;
      for (std::size_t i = 0; i < n; ++i)
        if (script->in_group(group, p.id[i], has_type ? p.type[i] : 0)) p.flags[i] |= core::kFrozen;
      rep.notes.push_back("frozen: the atoms of group " + group +
                          (opt.frozen_group.empty() ? " (fix freeze)" : ""));
      if (!has_type)
        for (const auto& g : script->groups)
          if (g.name == group && g.style == "type")
            fail(atoms_path, "dump has no column 'type' (group " + group + " is given by type)");
    }
  }
  for (std::size_t i = 0; i < n; ++i) rep.frozen += p.frozen(i);
  if (rep.frozen == 0)
    rep.notes.push_back("no frozen particles: only analytic walls can carry the load");
  for (std::size_t i = 1; i < n; ++i)
    if (p.id[i] == p.id[i - 1])
      fail(atoms_path, "atom id " + std::to_string(p.id[i]) + " appears twice");
  const bool planar = exp && exp->planar;
  if (planar) {
    for (std::size_t i = 0; i < n; ++i) {
      if (std::fabs(p.y[i]) > 1e-9)
        fail(atoms_path, "the experiment is 2-D (a monolayer in y = 0) but atom id " +
                             std::to_string(p.id[i]) + " has y = " + fmt(p.y[i]) +
                             " (a LAMMPS `dimension 2` run lies in x-y: not supported)");
      p.flags[i] |= core::kPlanar;
    }
  }
  const core::Box box = af.box;

  // gravity: from the experiment or the script's fix gravity, which must agree
  double gravity = 1.0;
  {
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
      fail(exp->file, "gravity " + fmt(*g_exp) + " differs from " +
                          (script->gravity ? "fix gravity " + fmt(*g_lmp) : "no fix gravity") +
                          " in " + script->file);
    if (g_exp)
      gravity = *g_exp;
    else if (g_lmp)
      gravity = *g_lmp;
    else
      rep.notes.push_back("gravity taken as 1 along -z (no experiment, no LAMMPS input)");
    if (gravity == 0)
      rep.notes.push_back("no gravity (no fix gravity in " + script->file +
                          "): the weight balances need it");
  }

  // id -> index (p is sorted by id)
  auto index_of = [&](double id_value, const std::string& file, std::size_t row) -> std::int32_t {
    const auto id = static_cast<std::int64_t>(id_value);
    const auto it = std::lower_bound(p.id.begin(), p.id.end(), id);
    if (it == p.id.end() || *it != id)
      fail(file, "entry " + std::to_string(row + 1) + " of timestep " +
                     std::to_string(af.timestep) + ": atom id " + std::to_string(id) +
                     " is not in " + atoms_path);
    return static_cast<std::int32_t>(it - p.id.begin());
  };

  // ---- contacts between particles ----
  std::vector<core::Contact> contacts;
  {
    const auto frames = read_dump(contacts_path);
    const DumpFrame& cf = pick_frame(frames, contacts_path, af.timestep, true);
    const auto kw = contact_keywords(cf, contacts_path, script);
    const auto* id1 = contact_column(cf, kw, "patom1", contacts_path, true);
    const auto* id2 = contact_column(cf, kw, "patom2", contacts_path, true);
    const std::vector<double>* fn[3] = {contact_column(cf, kw, "fx", contacts_path, true),
                                        contact_column(cf, kw, "fy", contacts_path, true),
                                        contact_column(cf, kw, "fz", contacts_path, true)};
    const std::vector<double>* ft[3] = {contact_column(cf, kw, "p1", contacts_path, true),
                                        contact_column(cf, kw, "p2", contacts_path, true),
                                        contact_column(cf, kw, "p3", contacts_path, true)};
    const auto* dist = contact_column(cf, kw, "dist", contacts_path, false);
    rep.rows = cf.rows();
    // what the dump's digits allow: a 6-digit dump (LAMMPS' default) rounds coordinates by
    // 5e-7 of their size, so distances by ~1e-6 of the box and directions by ~1e-6 of the
    // box over a diameter; 17 digits pass with 1e-10 to spare
    double extent = 1;
    for (int a = 0; a < 3; ++a)
      extent = std::max({extent, std::fabs(box.lo[static_cast<std::size_t>(a)]),
                         std::fabs(box.hi[static_cast<std::size_t>(a)])});
    const double dist_tol = 1e-5 * extent, dir_tol = 1e-4 + 1e-5 * extent;
    // (smaller id, larger id, entry) of every row: a pair listed twice is refused
    std::vector<std::array<std::int64_t, 3>> seen;
    seen.reserve(cf.rows());
    for (std::size_t k = 0; k < cf.rows(); ++k) {
      const std::int32_t a = index_of((*id1)[k], contacts_path, k);
      const std::int32_t b = index_of((*id2)[k], contacts_path, k);
      const auto ua = static_cast<std::size_t>(a), ub = static_cast<std::size_t>(b);
      auto pair = [&] {
        return "pair (" + std::to_string(p.id[ua]) + ", " + std::to_string(p.id[ub]) +
               ") at entry " + std::to_string(k + 1);
      };
      if (a == b) fail(contacts_path, pair() + ": an atom paired with itself");
      seen.push_back({std::min(p.id[ua], p.id[ub]), std::max(p.id[ua], p.id[ub]),
                      static_cast<std::int64_t>(k + 1)});
      const auto s =
          core::pair_separation(box, p.x[ua], p.y[ua], p.z[ua], p.x[ub], p.y[ub], p.z[ub]);
      const double r = std::sqrt(s.rsq);
      const double d = dist ? (*dist)[k] : r;
      const double radsum = p.radius[ua] + p.radius[ub];
      const double Fn[3] = {(*fn[0])[k], (*fn[1])[k], (*fn[2])[k]};
      const double Ft[3] = {(*ft[0])[k], (*ft[1])[k], (*ft[2])[k]};
      const double fn_mag = std::sqrt(Fn[0] * Fn[0] + Fn[1] * Fn[1] + Fn[2] * Fn[2]);
      const double ft_mag = std::sqrt(Ft[0] * Ft[0] + Ft[1] * Ft[1] + Ft[2] * Ft[2]);
      if (dist && std::fabs(d - r) > dist_tol)
        fail(contacts_path, pair() + ": dist " + fmt(d) + " but the atoms are " + fmt(r) +
                                " apart in " + atoms_path + " (dumps of different steps?)");
      if (!(d < radsum)) {
        // gran/* single() gives exactly zero force beyond contact: a pair without force is a
        // neighbour that does not touch; one with a force touched LAMMPS, and is a contact
        // whose overlap the dump's digits lost, unless it is apart by more than they allow
        if (fn_mag == 0 && ft_mag == 0) {
          ++rep.not_touching;
          continue;
        }
        if (d >= radsum + dist_tol)
          fail(contacts_path, pair() + " does not touch (distance " + fmt(d) + " >= " +
                                  fmt(radsum) + ") but carries a force: a cohesive model?");
      }
      if (p.frozen(ua) && p.frozen(ub)) {
        ++rep.frozen_pairs;
        continue;
      }
      const double nv[3] = {s.dx / r, s.dy / r, s.dz / r};
      // the normal force lies along the line of centres and the tangential one across it
      // (to the precision of the dump, dir_tol)
      const double cross[3] = {Fn[1] * nv[2] - Fn[2] * nv[1], Fn[2] * nv[0] - Fn[0] * nv[2],
                               Fn[0] * nv[1] - Fn[1] * nv[0]};
      const double along = std::fabs(Ft[0] * nv[0] + Ft[1] * nv[1] + Ft[2] * nv[2]);
      if (std::sqrt(cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2]) >
              dir_tol * fn_mag + 1e-300 ||
          along > dir_tol * (fn_mag + ft_mag))
        fail(contacts_path, pair() +
                                ": fx fy fz is not along the line of centres or p1 p2 p3 "
                                "not across it: the columns are not the normal and "
                                "tangential forces of a granular pair style");
      core::Contact c;
      c.i = a;
      c.j = b;
      c.nx = nv[0];
      c.ny = nv[1];
      c.nz = nv[2];
      c.fnx = Fn[0];
      c.fny = Fn[1];
      c.fnz = Fn[2];
      c.ftx = Ft[0];
      c.fty = Ft[1];
      c.ftz = Ft[2];
      c.overlap = std::max(0.0, radsum - d);
      contacts.push_back(c);
      ++rep.pairs;
    }
    std::sort(seen.begin(), seen.end());
    for (std::size_t k = 1; k < seen.size(); ++k)
      if (seen[k][0] == seen[k - 1][0] && seen[k][1] == seen[k - 1][1])
        fail(contacts_path, "pair (" + std::to_string(seen[k][0]) + ", " +
                                std::to_string(seen[k][1]) + ") appears twice (entries " +
                                std::to_string(seen[k - 1][2]) + " and " +
                                std::to_string(seen[k][2]) + ")");
  }

  // ---- analytic walls ----
  std::vector<WallSource> wall_src;
  std::vector<core::Wall> walls =
      script ? walls_of_script(*script, wall_src) : std::vector<core::Wall>{};
  if (exp && !exp->model.walls.empty() && !script)
    fail(exp->file,
         "has analytic walls: their contacts come from `fix wall/gran ... contacts` "
         "in " +
             atoms_path + ", which the LAMMPS input names (--lammps-input)");
  if (exp && script) {
    const auto& ew = exp->model.walls;
    bool same = ew.size() == walls.size();
    for (std::size_t w = 0; same && w < ew.size(); ++w) same = same_wall(ew[w], walls[w]);
    if (!same) {
      std::string a, b;
      for (const auto& w : ew) a += (a.empty() ? "" : ", ") + describe(w);
      for (const auto& w : walls) b += (b.empty() ? "" : ", ") + describe(w);
      fail(exp->file, "walls [" + a + "] differ from the fix wall/gran walls of " + script->file +
                          " [" + b + "] (same order: lo before hi)");
    }
    for (std::size_t w = 0; w < ew.size(); ++w) walls[w] = ew[w];  // the experiment's names
  }
  // particles_from_frame sorted the atoms by id: the frame's row of each particle
  std::vector<std::size_t> row(n);
  {
    const auto& ids = af.values[static_cast<std::size_t>(af.column("id"))];
    std::iota(row.begin(), row.end(), 0);
    std::sort(row.begin(), row.end(), [&](auto x, auto y) { return ids[x] < ids[y]; });
  }
  static const std::vector<LammpsWallFix> no_fixes;
  const std::vector<LammpsWallFix>& fixes =
      script ? script->walls : no_fixes;  // no copy: wall_src points in
  for (const auto& f : fixes) {
    if (!f.contacts)
      fail(script->file, "fix " + f.id + " wall/gran (line " + std::to_string(f.line) +
                             ") has no `contacts` keyword: the loads on the wall cannot be "
                             "imported (add it, and f_" +
                             f.id + "[1] ... f_" + f.id + "[8] to the atoms dump)");
    std::vector<const std::vector<double>*> col(8);
    for (int k = 0; k < 8; ++k) {
      const std::string name = "f_" + f.id + "[" + std::to_string(k + 1) + "]";
      const int c = af.column(name);
      if (c < 0 && k < 7)
        fail(atoms_path, "dump has no column '" + name + "' (fix " + f.id +
                             " wall/gran contacts: flag, force on the atom x y z, contact point "
                             "x y z, radius)");
      col[static_cast<std::size_t>(k)] = c < 0 ? nullptr : &af.values[static_cast<std::size_t>(c)];
    }
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t q = row[i];
      if ((*col[0])[q] == 0) continue;  // no contact with this fix's walls
      if (p.frozen(i)) {
        ++rep.frozen_wall_contacts;
        continue;
      }
      const double F[3] = {(*col[1])[q], (*col[2])[q], (*col[3])[q]};
      const double cp[3] = {(*col[4])[q], (*col[5])[q], (*col[6])[q]};
      // which of the fix's walls: the one whose surface holds the contact point
      std::size_t wi = walls.size();
      double best = INFINITY;
      for (std::size_t w = 0; w < wall_src.size(); ++w) {
        if (wall_src[w].fix != &f) continue;
        const double off = wall_src[w].axis >= 0
                               ? std::fabs(cp[wall_src[w].axis] - wall_src[w].position)
                               : std::fabs(std::hypot(cp[0], cp[1]) - wall_src[w].position);
        if (off < best) {
          best = off;
          wi = w;
        }
      }
      const std::string who = "atom id " + std::to_string(p.id[i]) + ", fix " + f.id;
      if (wi == walls.size() || best > 1e-6 * (1 + std::fabs(wall_src[wi].position)))
        fail(atoms_path, who + ": contact point (" + fmt(cp[0]) + ", " + fmt(cp[1]) + ", " +
                             fmt(cp[2]) + ") is not on the fix's wall");
      const double del[3] = {p.x[i] - cp[0], p.y[i] - cp[1], p.z[i] - cp[2]};
      const double r = std::sqrt(del[0] * del[0] + del[1] * del[1] + del[2] * del[2]);
      if (!(r > 0) || r > p.radius[i] * (1 + 1e-9))
        fail(atoms_path,
             who + ": contact point " + fmt(r) + " from the centre, radius " + fmt(p.radius[i]));
      core::Contact c;
      c.i = static_cast<std::int32_t>(i);
      c.j = -1;
      c.wall = static_cast<std::int32_t>(wi);
      c.nx = del[0] / r;
      c.ny = del[1] / r;
      c.nz = del[2] / r;
      // the fix gives the total force; its normal part is along del, the rest tangential
      const double fdotn = F[0] * c.nx + F[1] * c.ny + F[2] * c.nz;
      c.fnx = fdotn * c.nx;
      c.fny = fdotn * c.ny;
      c.fnz = fdotn * c.nz;
      c.ftx = F[0] - c.fnx;
      c.fty = F[1] - c.fny;
      c.ftz = F[2] - c.fnz;
      c.overlap = p.radius[i] - r;
      contacts.push_back(c);
      ++rep.wall_contacts;
    }
  }
  if (!script) {
    // f_ID[1] .. f_ID[8] without the script that says which walls they are
    for (const auto& c : af.columns) {
      char kind = 0;
      std::string id;
      int index = 0;
      if (split_reference(c, kind, id, index) && kind == 'f' && index == 8 &&
          af.column("f_" + id + "[1]") >= 0)
        fail(atoms_path, "columns f_" + id + "[1..8] look like the contacts of fix " + id +
                             " wall/gran: give the LAMMPS input that defines it (--lammps-input)");
    }
  }

  // ---- residual forces and their consistency with the contacts ----
  std::vector<double> cf(3 * n, 0.0);
  double fn_sum = 0;
  for (const auto& c : contacts) {
    const double F[3] = {c.fnx + c.ftx, c.fny + c.fty, c.fnz + c.ftz};
    fn_sum += std::sqrt(c.fnx * c.fnx + c.fny * c.fny + c.fnz * c.fnz);
    for (int a = 0; a < 3; ++a) {
      cf[3 * static_cast<std::size_t>(c.i) + static_cast<std::size_t>(a)] += F[a];
      if (c.j >= 0) cf[3 * static_cast<std::size_t>(c.j) + static_cast<std::size_t>(a)] -= F[a];
    }
  }
  const double fn_mean = contacts.empty() ? 1.0 : fn_sum / static_cast<double>(contacts.size());
  rep.has_forces = af.column("fx") >= 0 && af.column("fy") >= 0 && af.column("fz") >= 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (p.frozen(i)) continue;
    const double expect[3] = {cf[3 * i], cf[3 * i + 1], cf[3 * i + 2] - p.mass[i] * gravity};
    if (rep.has_forces) {
      const double f[3] = {p.fx[i], p.fy[i], p.fz[i]};
      for (int a = 0; a < 3; ++a)
        rep.force_mismatch = std::max(rep.force_mismatch, std::fabs(expect[a] - f[a]) / fn_mean);
    } else {
      p.fx[i] = expect[0];
      p.fy[i] = expect[1];
      p.fz[i] = expect[2];
    }
  }
  if (!rep.has_forces)
    rep.notes.push_back(
        "atoms dump has no fx fy fz: the residual forces are rebuilt from the "
        "contacts and gravity");
  else if (rep.force_mismatch > 1e-6)
    rep.notes.push_back(
        "warning: the contacts and gravity differ from the dumped forces by up to " +
        fmt(rep.force_mismatch) +
        " of the mean normal force: contacts missing from the dumps, fewer than 17 digits "
        "(dump_modify format float %.17g), or not a snapshot of one force evaluation (dump "
        "after `run 0`, with `newton on`; docs/LAMMPS_IMPORT.md)");

  // ---- static? ----
  const bool has_v = af.column("vx") >= 0 && af.column("vy") >= 0 && af.column("vz") >= 0;
  std::size_t mobile = n - rep.frozen;
  double ke = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (p.frozen(i)) continue;
    const double m = p.mass[i], I = 0.4 * m * p.radius[i] * p.radius[i];
    ke += 0.5 * m * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]) +
          0.5 * I * (p.wx[i] * p.wx[i] + p.wy[i] * p.wy[i] + p.wz[i] * p.wz[i]);
  }
  const double threshold = opt.static_threshold ? *opt.static_threshold
                           : exp                ? exp->static_threshold
                                                : 1e-10;
  ensemble::ParticleState st;
  std::ostringstream msg;
  msg << "imported from LAMMPS (" << atoms_path << ", " << contacts_path << ", timestep "
      << af.timestep << "): ";
  if (has_v) {
    rep.ke_per_grain = mobile ? ke / static_cast<double>(mobile) : 0.0;
    st.is_static = rep.ke_per_grain < threshold;
    msg << "kinetic energy per mobile grain " << rep.ke_per_grain << " (threshold " << threshold
        << ", one snapshot: no window)";
  } else {
    st.is_static = opt.assume_static;
    msg << "no velocities in the dump: "
        << (opt.assume_static ? "assumed static" : "not known static");
  }
  if (af.column("omegax") < 0 && has_v) msg << "; no omega in the dump (taken as 0)";

  st.kind = "state";
  if (exp) {
    st.provenance.experiment = exp->source;
  } else {
    st.provenance.experiment = {{"name", "lammps_import"}, {"gravity", {0.0, 0.0, -gravity}}};
  }
  st.provenance.realisation = opt.realisation;
  st.particles = std::move(p);
  st.contacts = std::move(contacts);
  st.walls = walls;
  st.wall_forces.assign(walls.size(), {0, 0, 0});
  for (const auto& c : st.contacts)
    if (c.j < 0)
      for (int a = 0; a < 3; ++a)
        st.wall_forces[static_cast<std::size_t>(c.wall)][static_cast<std::size_t>(a)] +=
            a == 0   ? c.fnx + c.ftx
            : a == 1 ? c.fny + c.fty
                     : c.fnz + c.ftz;
  st.box = box;
  st.planar = planar;
  st.step = af.timestep;
  const double dt = script && script->timestep ? *script->timestep : exp ? exp->model.dt : 0.0;
  st.time = static_cast<double>(af.timestep) * dt;
  st.message = msg.str();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  st.record.retained = static_cast<std::int64_t>(mobile);
  st.record.inserted = static_cast<std::int64_t>(mobile);
  st.record.steps = af.timestep;
  st.record.contacts = static_cast<std::int64_t>(st.contacts.size());
  st.record.packing_fraction = st.record.angle_of_repose = nan;
  st.record.coordination = st.record.coordination_no_rattlers = st.record.rattler_fraction = nan;
  st.record.phase_timers = "(imported from LAMMPS)";
  canonical_order(st);
  return st;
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

namespace {

// A LAMMPS ID from a wall name: letters, digits and underscores.
std::string lammps_id(const std::string& name, std::size_t w) {
  std::string id;
  for (char c : name) id += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  if (id.empty()) id = "wall" + std::to_string(w);
  return id;
}

std::string gran_line(const core::ContactParams& m, double mu) {
  const int dampflag = m.gamma_t != 0.0 ? 1 : 0;
  return std::string(m.law == core::ContactLaw::hertz ? "hertz" : "hooke") + "/history " +
         fmt(m.kn) + " " + fmt(m.kt) + " " + fmt(m.gamma_n) + " " + fmt(m.gamma_t) + " " + fmt(mu) +
         " " + std::to_string(dampflag);
}

// "1:40 45 50:52" for a sorted list of ids.
std::string id_sequences(std::vector<std::int64_t> ids) {
  std::sort(ids.begin(), ids.end());
  std::string s;
  for (std::size_t a = 0; a < ids.size();) {
    std::size_t b = a;
    while (b + 1 < ids.size() && ids[b + 1] == ids[b] + 1) ++b;
    s += (s.empty() ? "" : " ") + std::to_string(ids[a]);
    if (b > a) s += ":" + std::to_string(ids[b]);
    a = b + 1;
  }
  return s;
}

}  // namespace

void write_lammps_dumps(const ensemble::ParticleState& s, const core::ContactParams& model,
                        double gravity, const std::string& atoms_path,
                        const std::string& contacts_path, const std::string& script_path) {
  const auto& p = s.particles;
  const std::size_t n = p.size();
  std::ostringstream in;
  in << "# LAMMPS commands behind " << atoms_path << " and " << contacts_path
     << " (written by forceline from a static state): import them with\n"
     << "#   forceline import-lammps " << atoms_path << " " << contacts_path << " --lammps-input "
     << script_path << " ...\n"
     << "units lj\natom_style sphere\n"
     << "pair_style gran/" << gran_line(model, model.mu) << "\npair_coeff * *\n";
  std::vector<std::int64_t> frozen_ids;
  for (std::size_t i = 0; i < n; ++i)
    if (p.frozen(i)) frozen_ids.push_back(p.id[i]);
  if (!frozen_ids.empty())
    in << "group frozen id " << id_sequences(frozen_ids) << "\nfix freeze frozen freeze\n";
  in << "fix gravity all gravity " << fmt(gravity) << " vector 0 0 -1\n";
  std::vector<ExtraColumn> extra;
  std::vector<std::string> ids;
  for (std::size_t w = 0; w < s.walls.size(); ++w) {
    const core::Wall& wall = s.walls[w];
    std::string id = lammps_id(wall.name, w);
    while (std::find(ids.begin(), ids.end(), id) != ids.end())
      id.append(1, '_').append(std::to_string(w));
    ids.push_back(id);
    in << "fix " << id << " all wall/gran " << gran_line(model, wall.mu) << " ";
    if (wall.kind == core::WallKind::plane) {
      in << "xyz"[wall.axis] << "plane " << fmt(wall.position) << " NULL";
    } else {
      if (wall.cx != 0 || wall.cy != 0 || std::isfinite(wall.zlo) || std::isfinite(wall.zhi))
        throw std::invalid_argument("wall '" + wall.name +
                                    "': LAMMPS' zcylinder is infinite and about x = y = 0");
      in << "zcylinder " << fmt(wall.radius);
    }
    in << " contacts\n";
    // fix wall/gran contacts: flag, force on the atom, contact point, radius
    std::vector<std::vector<double>> col(8, std::vector<double>(n, 0.0));
    for (const auto& c : s.contacts) {
      if (c.j >= 0 || static_cast<std::size_t>(c.wall) != w) continue;
      const auto i = static_cast<std::size_t>(c.i);
      const double r = p.radius[i] - c.overlap;  // |centre - contact point|
      const double v[8] = {1.0,
                           c.fnx + c.ftx,
                           c.fny + c.fty,
                           c.fnz + c.ftz,
                           p.x[i] - r * c.nx,
                           p.y[i] - r * c.ny,
                           p.z[i] - r * c.nz,
                           p.radius[i]};
      for (int k = 0; k < 8; ++k) col[static_cast<std::size_t>(k)][i] = v[k];
    }
    for (int k = 0; k < 8; ++k)
      extra.push_back({"f_" + id + "[" + std::to_string(k + 1) + "]",
                       std::move(col[static_cast<std::size_t>(k)])});
  }
  write_dump_file(atoms_path, p, s.box, s.step, extra);
  write_contact_dump_file(contacts_path, p, s.contacts, s.box, s.step);
  ensemble::write_text_atomically(script_path, in.str());
}

}  // namespace forceline::interop
