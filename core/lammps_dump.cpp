#include "core/lammps_dump.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace forceline::core {

int DumpFrame::column(const std::string& name) const {
  for (std::size_t c = 0; c < columns.size(); ++c)
    if (columns[c] == name) return static_cast<int>(c);
  return -1;
}

const std::vector<double>& DumpFrame::require(const std::string& name,
                                              const std::string& file) const {
  const int c = column(name);
  if (c < 0) throw std::runtime_error(file + ": dump has no column '" + name + "'");
  return values[static_cast<std::size_t>(c)];
}

std::vector<DumpFrame> read_dump(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open dump file");
  std::vector<DumpFrame> frames;
  std::string line;
  std::size_t lineno = 0;
  auto fail = [&](const std::string& what) {
    throw std::runtime_error(path + ":" + std::to_string(lineno) + ": " + what);
  };
  auto next = [&]() -> bool {
    if (!std::getline(in, line)) return false;
    ++lineno;
    return true;
  };
  while (next()) {
    if (line.empty()) continue;
    if (line.rfind("ITEM: TIMESTEP", 0) != 0) fail("expected 'ITEM: TIMESTEP', got '" + line + "'");
    DumpFrame f;
    if (!next()) fail("truncated after TIMESTEP");
    f.timestep = std::stoll(line);
    if (!next() || line.rfind("ITEM: NUMBER OF ATOMS", 0) != 0)
      fail("expected 'ITEM: NUMBER OF ATOMS'");
    if (!next()) fail("truncated after NUMBER OF ATOMS");
    const long long natoms = std::stoll(line);
    if (natoms < 0) fail("negative atom count");
    if (!next() || line.rfind("ITEM: BOX BOUNDS", 0) != 0) fail("expected 'ITEM: BOX BOUNDS'");
    {
      std::istringstream ss(line.substr(16));
      std::string flag;
      for (int a = 0; a < 3 && ss >> flag; ++a)
        f.box.periodic[static_cast<std::size_t>(a)] = flag == "pp";
    }
    for (int a = 0; a < 3; ++a) {
      if (!next()) fail("truncated box bounds");
      std::istringstream ss(line);
      if (!(ss >> f.box.lo[static_cast<std::size_t>(a)] >> f.box.hi[static_cast<std::size_t>(a)]))
        fail("bad box bounds line");
    }
    if (!next() || line.rfind("ITEM: ATOMS", 0) != 0) fail("expected 'ITEM: ATOMS'");
    {
      std::istringstream ss(line.substr(11));
      std::string c;
      while (ss >> c) f.columns.push_back(c);
    }
    if (f.columns.empty()) fail("no columns in 'ITEM: ATOMS'");
    f.values.assign(f.columns.size(), std::vector<double>(static_cast<std::size_t>(natoms)));
    for (long long a = 0; a < natoms; ++a) {
      if (!next()) fail("truncated: expected " + std::to_string(natoms) + " atoms");
      const char* s = line.c_str();
      for (std::size_t c = 0; c < f.columns.size(); ++c) {
        char* end = nullptr;
        const double v = std::strtod(s, &end);
        if (end == s) fail("expected " + std::to_string(f.columns.size()) + " numbers per atom");
        f.values[c][static_cast<std::size_t>(a)] = v;
        s = end;
      }
    }
    frames.push_back(std::move(f));
  }
  return frames;
}

Particles particles_from_frame(const DumpFrame& f, const std::string& file,
                               const std::vector<int>& frozen_types) {
  const auto& id = f.require("id", file);
  const std::size_t n = f.atoms();
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return id[a] < id[b]; });
  auto col = [&](const char* name) {
    return f.column(name) >= 0 ? &f.values[static_cast<std::size_t>(f.column(name))] : nullptr;
  };
  const auto& x = f.require("x", file);
  const auto& y = f.require("y", file);
  const auto& z = f.require("z", file);
  const auto& radius = f.require("radius", file);
  const auto* type = col("type");
  const auto* mass = col("mass");
  const char* vnames[6] = {"vx", "vy", "vz", "omegax", "omegay", "omegaz"};
  const std::vector<double>* vel[6];
  for (int k = 0; k < 6; ++k) vel[k] = col(vnames[k]);
  Particles p;
  p.reserve(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t a = order[k];
    const double r = radius[a];
    if (!(r > 0))
      throw std::runtime_error(file + ": atom id " + std::to_string(static_cast<long long>(id[a])) +
                               " has radius " + std::to_string(r) + " (must be > 0)");
    const int t = type ? static_cast<int>((*type)[a]) : 1;
    const double m = mass ? (*mass)[a] : 8.0 * r * r * r;  // rho_s = 6/pi: m = d^3
    std::uint32_t fl = 0;
    if (std::find(frozen_types.begin(), frozen_types.end(), t) != frozen_types.end()) fl |= kFrozen;
    const std::size_t i = p.add(static_cast<std::int64_t>(id[a]), x[a], y[a], z[a], r, m, t, fl);
    if (vel[0]) p.vx[i] = (*vel[0])[a];
    if (vel[1]) p.vy[i] = (*vel[1])[a];
    if (vel[2]) p.vz[i] = (*vel[2])[a];
    if (vel[3]) p.wx[i] = (*vel[3])[a];
    if (vel[4]) p.wy[i] = (*vel[4])[a];
    if (vel[5]) p.wz[i] = (*vel[5])[a];
  }
  return p;
}

void write_dump(std::ostream& out, const Particles& p, const Box& box, std::int64_t timestep) {
  const std::size_t n = p.size();
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
  out << "ITEM: TIMESTEP\n" << timestep << "\nITEM: NUMBER OF ATOMS\n" << n << "\nITEM: BOX BOUNDS";
  for (int a = 0; a < 3; ++a) out << (box.periodic[static_cast<std::size_t>(a)] ? " pp" : " ff");
  out << "\n";
  char buf[640];
  for (int a = 0; a < 3; ++a) {
    std::snprintf(buf, sizeof buf, "%.17g %.17g\n", box.lo[static_cast<std::size_t>(a)],
                  box.hi[static_cast<std::size_t>(a)]);
    out << buf;
  }
  out << "ITEM: ATOMS id type x y z vx vy vz omegax omegay omegaz radius mass fx fy fz tqx tqy "
         "tqz\n";
  for (std::size_t k : order) {
    std::snprintf(buf, sizeof buf,
                  "%lld %d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g "
                  "%.17g %.17g %.17g %.17g %.17g %.17g\n",
                  static_cast<long long>(p.id[k]), p.type[k], p.x[k], p.y[k], p.z[k], p.vx[k],
                  p.vy[k], p.vz[k], p.wx[k], p.wy[k], p.wz[k], p.radius[k], p.mass[k], p.fx[k],
                  p.fy[k], p.fz[k], p.tx[k], p.ty[k], p.tz[k]);
    out << buf;
  }
}

void write_dump_file(const std::string& path, const Particles& p, const Box& box,
                     std::int64_t timestep) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw std::runtime_error(path + ": cannot write dump file");
    write_dump(out, p, box, timestep);
    out.flush();
    if (!out) throw std::runtime_error(path + ": write failed (disk full?)");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::runtime_error(path + ": cannot rename temporary file into place");
}

}  // namespace forceline::core
