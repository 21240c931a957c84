// The contacts of a LAMMPS import: pairs from the `dump local` frame, walls from the
// per-atom output of `fix wall/gran ... contacts`, and the force balance that checks them.
#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include "core/neighbor_list.hpp"
#include "interop/lammps_import_steps.hpp"

namespace forceline::interop::import_steps {

namespace {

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

// The columns of the contacts frame that the import reads.
struct ContactColumns {
  const std::vector<double>* id1;
  const std::vector<double>* id2;
  std::array<const std::vector<double>*, 3> fn, ft;
  const std::vector<double>* dist;  // optional
};

ContactColumns contact_columns(const DumpFrame& cf, const std::string& path,
                               const LammpsScript* script) {
  const auto kw = contact_keywords(cf, path, script);
  auto col = [&](const char* k) { return contact_column(cf, kw, k, path, true); };
  return {col("patom1"),
          col("patom2"),
          {col("fx"), col("fy"), col("fz")},
          {col("p1"), col("p2"), col("p3")},
          contact_column(cf, kw, "dist", path, false)};
}

// The index of atom `id_value` in p (sorted by id); throws naming the entry otherwise.
std::int32_t index_of(const core::Particles& p, double id_value, const std::string& file,
                      std::size_t row, std::int64_t timestep, const std::string& atoms_path) {
  const auto id = static_cast<std::int64_t>(id_value);
  const auto it = std::lower_bound(p.id.begin(), p.id.end(), id);
  if (it == p.id.end() || *it != id)
    fail(file, "entry " + std::to_string(row + 1) + " of timestep " + std::to_string(timestep) +
                   ": atom id " + std::to_string(id) + " is not in " + atoms_path);
  return static_cast<std::int32_t>(it - p.id.begin());
}

// Whether the normal force lies along the line of centres nv and the tangential one across
// it (to the precision of the dump, dir_tol).
bool along_and_across(const double Fn[3], const double Ft[3], const double nv[3], double fn_mag,
                      double ft_mag, double dir_tol) {
  const double cross[3] = {Fn[1] * nv[2] - Fn[2] * nv[1], Fn[2] * nv[0] - Fn[0] * nv[2],
                           Fn[0] * nv[1] - Fn[1] * nv[0]};
  const double along = std::fabs(Ft[0] * nv[0] + Ft[1] * nv[1] + Ft[2] * nv[2]);
  return !(std::sqrt(cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2]) >
               dir_tol * fn_mag + 1e-300 ||
           along > dir_tol * (fn_mag + ft_mag));
}

// (smaller id, larger id, entry) of every row: a pair listed twice is refused.
void check_listed_once(std::vector<std::array<std::int64_t, 3>> seen, const std::string& path) {
  std::sort(seen.begin(), seen.end());
  for (std::size_t k = 1; k < seen.size(); ++k)
    if (seen[k][0] == seen[k - 1][0] && seen[k][1] == seen[k - 1][1])
      fail(path, "pair (" + std::to_string(seen[k][0]) + ", " + std::to_string(seen[k][1]) +
                     ") appears twice (entries " + std::to_string(seen[k - 1][2]) + " and " +
                     std::to_string(seen[k][2]) + ")");
}

}  // namespace

std::vector<core::Contact> pair_contacts(const core::Particles& p, const DumpFrame& af,
                                         const std::string& atoms_path,
                                         const std::string& contacts_path,
                                         const LammpsScript* script, LammpsImportReport& rep) {
  const core::Box& box = af.box;
  const auto frames = read_dump(contacts_path);
  const DumpFrame& cf = pick_frame(frames, contacts_path, af.timestep, true);
  const ContactColumns col = contact_columns(cf, contacts_path, script);
  rep.rows = cf.rows();
  // what the dump's digits allow: a 6-digit dump (LAMMPS' default) rounds coordinates by
  // 5e-7 of their size, so distances by ~1e-6 of the box and directions by ~1e-6 of the
  // box over a diameter; 17 digits pass with 1e-10 to spare
  double extent = 1;
  for (int a = 0; a < 3; ++a)
    extent = std::max({extent, std::fabs(box.lo[static_cast<std::size_t>(a)]),
                       std::fabs(box.hi[static_cast<std::size_t>(a)])});
  const double dist_tol = 1e-5 * extent, dir_tol = 1e-4 + 1e-5 * extent;
  std::vector<core::Contact> contacts;
  std::vector<std::array<std::int64_t, 3>> seen;
  seen.reserve(cf.rows());
  for (std::size_t k = 0; k < cf.rows(); ++k) {
    const std::int32_t a = index_of(p, (*col.id1)[k], contacts_path, k, af.timestep, atoms_path);
    const std::int32_t b = index_of(p, (*col.id2)[k], contacts_path, k, af.timestep, atoms_path);
    const auto ua = static_cast<std::size_t>(a), ub = static_cast<std::size_t>(b);
    auto pair = [&] {
      return "pair (" + std::to_string(p.id[ua]) + ", " + std::to_string(p.id[ub]) + ") at entry " +
             std::to_string(k + 1);
    };
    if (a == b) fail(contacts_path, pair() + ": an atom paired with itself");
    seen.push_back({std::min(p.id[ua], p.id[ub]), std::max(p.id[ua], p.id[ub]),
                    static_cast<std::int64_t>(k + 1)});
    const auto s = core::pair_separation(box, p.x[ua], p.y[ua], p.z[ua], p.x[ub], p.y[ub], p.z[ub]);
    const double r = std::sqrt(s.rsq);
    const double d = col.dist ? (*col.dist)[k] : r;
    const double radsum = p.radius[ua] + p.radius[ub];
    const double Fn[3] = {(*col.fn[0])[k], (*col.fn[1])[k], (*col.fn[2])[k]};
    const double Ft[3] = {(*col.ft[0])[k], (*col.ft[1])[k], (*col.ft[2])[k]};
    const double fn_mag = std::sqrt(Fn[0] * Fn[0] + Fn[1] * Fn[1] + Fn[2] * Fn[2]);
    const double ft_mag = std::sqrt(Ft[0] * Ft[0] + Ft[1] * Ft[1] + Ft[2] * Ft[2]);
    if (col.dist && std::fabs(d - r) > dist_tol)
      fail(contacts_path, pair() + ": dist " + exact_number(d) + " but the atoms are " +
                              exact_number(r) + " apart in " + atoms_path +
                              " (dumps of different steps?)");
    if (!(d < radsum)) {
      // gran/* single() gives exactly zero force beyond contact: a pair without force is a
      // neighbour that does not touch; one with a force touched LAMMPS, and is a contact
      // whose overlap the dump's digits lost, unless it is apart by more than they allow
      if (fn_mag == 0 && ft_mag == 0) {
        ++rep.not_touching;
        continue;
      }
      if (d >= radsum + dist_tol)
        fail(contacts_path, pair() + " does not touch (distance " + exact_number(d) + " >= " +
                                exact_number(radsum) + ") but carries a force: a cohesive model?");
    }
    if (p.frozen(ua) && p.frozen(ub)) {
      ++rep.frozen_pairs;
      continue;
    }
    const double nv[3] = {s.dx / r, s.dy / r, s.dz / r};
    if (!along_and_across(Fn, Ft, nv, fn_mag, ft_mag, dir_tol))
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
  check_listed_once(std::move(seen), contacts_path);
  return contacts;
}

namespace {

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
  if (w.kind == core::WallKind::cylinder) return "cylinder of radius " + exact_number(w.radius);
  return std::string("plane ") + "xyz"[w.axis] + " = " + exact_number(w.position);
}

}  // namespace

ImportedWalls import_walls(const ensemble::Experiment* exp, const LammpsScript* script,
                           const std::string& atoms_path) {
  ImportedWalls out;
  if (script) out.walls = walls_of_script(*script, out.source);
  std::vector<core::Wall>& walls = out.walls;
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
  return out;
}

namespace {

// The 8 per-atom columns f_ID[1..8] of fix f (flag, force on the atom, contact point, radius;
// the radius may be missing).
std::vector<const std::vector<double>*> wall_fix_columns(const DumpFrame& af,
                                                         const std::string& atoms_path,
                                                         const LammpsScript& script,
                                                         const LammpsWallFix& f) {
  if (!f.contacts)
    fail(script.file, "fix " + f.id + " wall/gran (line " + std::to_string(f.line) +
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
  return col;
}

// f_ID[1] .. f_ID[8] without the script that says which walls they are: refused.
void refuse_unnamed_wall_columns(const DumpFrame& af, const std::string& atoms_path) {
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

// Which of fix f's walls holds the contact point cp: the one whose surface it lies on.
std::size_t wall_of_point(const ImportedWalls& walls, const LammpsWallFix& f, const double cp[3],
                          double& best) {
  std::size_t wi = walls.walls.size();
  best = INFINITY;
  for (std::size_t w = 0; w < walls.source.size(); ++w) {
    const WallSource& s = walls.source[w];
    if (s.fix != &f) continue;
    const double off = s.axis >= 0 ? std::fabs(cp[s.axis] - s.position)
                                   : std::fabs(std::hypot(cp[0], cp[1]) - s.position);
    if (off < best) {
      best = off;
      wi = w;
    }
  }
  return wi;
}

}  // namespace

void add_wall_contacts(const core::Particles& p, const DumpFrame& af, const std::string& atoms_path,
                       const LammpsScript* script, const ImportedWalls& walls,
                       std::vector<core::Contact>& contacts, LammpsImportReport& rep) {
  if (!script) {
    refuse_unnamed_wall_columns(af, atoms_path);
    return;
  }
  // particles_from_frame sorted the atoms by id: the frame's row of each particle
  const std::size_t n = p.size();
  std::vector<std::size_t> row(n);
  {
    const auto& ids = af.values[static_cast<std::size_t>(af.column("id"))];
    std::iota(row.begin(), row.end(), 0);
    std::sort(row.begin(), row.end(), [&](auto x, auto y) { return ids[x] < ids[y]; });
  }
  for (const auto& f : script->walls) {  // by reference: walls.source points in
    const auto col = wall_fix_columns(af, atoms_path, *script, f);
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t q = row[i];
      if ((*col[0])[q] == 0) continue;  // no contact with this fix's walls
      if (p.frozen(i)) {
        ++rep.frozen_wall_contacts;
        continue;
      }
      const double F[3] = {(*col[1])[q], (*col[2])[q], (*col[3])[q]};
      const double cp[3] = {(*col[4])[q], (*col[5])[q], (*col[6])[q]};
      double best = 0;
      const std::size_t wi = wall_of_point(walls, f, cp, best);
      const std::string who = "atom id " + std::to_string(p.id[i]) + ", fix " + f.id;
      if (wi == walls.walls.size() || best > 1e-6 * (1 + std::fabs(walls.source[wi].position)))
        fail(atoms_path, who + ": contact point (" + exact_number(cp[0]) + ", " +
                             exact_number(cp[1]) + ", " + exact_number(cp[2]) +
                             ") is not on the fix's wall");
      const double del[3] = {p.x[i] - cp[0], p.y[i] - cp[1], p.z[i] - cp[2]};
      const double r = std::sqrt(del[0] * del[0] + del[1] * del[1] + del[2] * del[2]);
      if (!(r > 0) || r > p.radius[i] * (1 + 1e-9))
        fail(atoms_path, who + ": contact point " + exact_number(r) + " from the centre, radius " +
                             exact_number(p.radius[i]));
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
}

void balance_forces(core::Particles& p, const std::vector<core::Contact>& contacts,
                    const DumpFrame& af, double gravity, LammpsImportReport& rep) {
  const std::size_t n = p.size();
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
        exact_number(rep.force_mismatch) +
        " of the mean normal force: contacts missing from the dumps, fewer than 17 digits "
        "(dump_modify format float %.17g), or not a snapshot of one force evaluation (dump "
        "after `run 0`, with `newton on`; docs/LAMMPS_IMPORT.md)");
}

}  // namespace forceline::interop::import_steps
