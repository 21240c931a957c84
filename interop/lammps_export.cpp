#include "interop/lammps_export.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "interop/lammps_contact_line.hpp"
#include "interop/lammps_dump.hpp"
#include "io/atomic_write.hpp"

namespace forceline::interop {

namespace {

// A LAMMPS ID from a wall name: letters, digits and underscores.
std::string lammps_id(const std::string& name, std::size_t w) {
  std::string id;
  for (char c : name) id += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  if (id.empty()) id = "wall" + std::to_string(w);
  return id;
}

// "1:40 45 50:52" for a sorted list of ids.
std::string id_sequences(std::vector<std::int64_t> ids) {
  std::sort(ids.begin(), ids.end());
  std::string s;
  for (std::size_t a = 0; a < ids.size();) {
    std::size_t b = a;
    while (b + 1 < ids.size() && ids[b + 1] == ids[b] + 1) ++b;
    // appended piece by piece: GCC 12 warns (-Wrestrict, a false positive) on
    // `const char* + std::string&&` here
    if (!s.empty()) s += ' ';
    s += std::to_string(ids[a]);
    if (b > a) s.append(1, ':').append(std::to_string(ids[b]));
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
     << gran_pair_lines(model);
  std::vector<std::int64_t> frozen_ids;
  for (std::size_t i = 0; i < n; ++i)
    if (p.frozen(i)) frozen_ids.push_back(p.id[i]);
  if (!frozen_ids.empty())
    in << "group frozen id " << id_sequences(frozen_ids) << "\nfix freeze frozen freeze\n";
  in << "fix gravity all gravity " << exact_number(gravity) << " vector 0 0 -1\n";
  std::vector<ExtraColumn> extra;
  std::vector<std::string> ids;
  for (std::size_t w = 0; w < s.walls.size(); ++w) {
    const core::Wall& wall = s.walls[w];
    std::string id = lammps_id(wall.name, w);
    while (std::find(ids.begin(), ids.end(), id) != ids.end())
      id.append(1, '_').append(std::to_string(w));
    ids.push_back(id);
    in << "fix " << id << " all wall/gran " << gran_model_words(model, wall.mu) << " ";
    if (wall.kind == core::WallKind::plane) {
      in << "xyz"[wall.axis] << "plane " << exact_number(wall.position) << " NULL";
    } else {
      if (wall.cx != 0 || wall.cy != 0 || std::isfinite(wall.zlo) || std::isfinite(wall.zhi))
        throw std::invalid_argument("wall '" + wall.name +
                                    "': LAMMPS' zcylinder is infinite and about x = y = 0");
      in << "zcylinder " << exact_number(wall.radius);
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
  io::write_text_atomically(script_path, in.str());
}

}  // namespace forceline::interop
