#include "interop/lammps_dump.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include "core/neighbor_list.hpp"

namespace forceline::interop {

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
    // dump custom counts atoms, dump local counts entries; the rest of the frame is alike
    if (!next()) fail("truncated after TIMESTEP");
    if (line.rfind("ITEM: NUMBER OF ENTRIES", 0) == 0)
      f.local = true;
    else if (line.rfind("ITEM: NUMBER OF ATOMS", 0) != 0)
      fail("expected 'ITEM: NUMBER OF ATOMS' or 'ITEM: NUMBER OF ENTRIES', got '" + line + "'");
    const char* what = f.local ? "entries" : "atoms";
    if (!next()) fail(std::string("truncated after the number of ") + what);
    const long long natoms = std::stoll(line);
    if (natoms < 0) fail(std::string("negative number of ") + what);
    if (!next() || line.rfind("ITEM: BOX BOUNDS", 0) != 0) fail("expected 'ITEM: BOX BOUNDS'");
    {
      std::istringstream ss(line.substr(16));
      std::string flag;
      for (int a = 0; a < 3 && ss >> flag; ++a) {
        if (flag == "xy" || flag == "xz" || flag == "yz")
          fail("a triclinic box is not supported (orthogonal boxes only)");
        f.box.periodic[static_cast<std::size_t>(a)] = flag == "pp";
      }
    }
    for (int a = 0; a < 3; ++a) {
      if (!next()) fail("truncated box bounds");
      std::istringstream ss(line);
      if (!(ss >> f.box.lo[static_cast<std::size_t>(a)] >> f.box.hi[static_cast<std::size_t>(a)]))
        fail("bad box bounds line");
    }
    const std::string item = f.local ? "ITEM: ENTRIES" : "ITEM: ATOMS";
    if (!next() || line.rfind(item, 0) != 0) fail("expected '" + item + "'");
    {
      std::istringstream ss(line.substr(item.size()));
      std::string c;
      while (ss >> c) {
        if (std::find(f.columns.begin(), f.columns.end(), c) != f.columns.end())
          fail("column '" + c + "' appears twice in '" + item + "'");
        f.columns.push_back(c);
      }
    }
    if (f.columns.empty()) fail("no columns in '" + item + "'");
    f.values.assign(f.columns.size(), std::vector<double>(static_cast<std::size_t>(natoms)));
    const std::string row = f.local ? "entry" : "atom";
    for (long long a = 0; a < natoms; ++a) {
      if (!next()) fail("truncated: expected " + std::to_string(natoms) + " " + what);
      const char* s = line.c_str();
      for (std::size_t c = 0; c < f.columns.size(); ++c) {
        char* end = nullptr;
        const double v = std::strtod(s, &end);
        if (end == s) fail("expected " + std::to_string(f.columns.size()) + " numbers per " + row);
        f.values[c][static_cast<std::size_t>(a)] = v;
        s = end;
      }
    }
    frames.push_back(std::move(f));
  }
  return frames;
}

core::Particles particles_from_frame(const DumpFrame& f, const std::string& file,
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
  // optional per-atom vectors, in the order of `dst` below
  const char* vnames[12] = {"vx", "vy", "vz", "omegax", "omegay", "omegaz",
                            "fx", "fy", "fz", "tqx",    "tqy",    "tqz"};
  const std::vector<double>* vel[12];
  for (int k = 0; k < 12; ++k) vel[k] = col(vnames[k]);
  core::Particles p;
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
    if (std::find(frozen_types.begin(), frozen_types.end(), t) != frozen_types.end())
      fl |= core::kFrozen;
    const std::size_t i = p.add(static_cast<std::int64_t>(id[a]), x[a], y[a], z[a], r, m, t, fl);
    std::vector<double>* dst[12] = {&p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz,
                                    &p.fx, &p.fy, &p.fz, &p.tx, &p.ty, &p.tz};
    for (int c = 0; c < 12; ++c)
      if (vel[c]) (*dst[c])[i] = (*vel[c])[a];
  }
  return p;
}

namespace {

// The frame header both dumps share: timestep, count, box.
void write_header(std::ostream& out, const char* count_item, std::size_t n, const core::Box& box,
                  std::int64_t timestep) {
  out << "ITEM: TIMESTEP\n"
      << timestep << "\nITEM: " << count_item << "\n"
      << n << "\nITEM: BOX BOUNDS";
  for (int a = 0; a < 3; ++a) out << (box.periodic[static_cast<std::size_t>(a)] ? " pp" : " ff");
  out << "\n";
  char buf[64];
  for (int a = 0; a < 3; ++a) {
    std::snprintf(buf, sizeof buf, "%.17g %.17g\n", box.lo[static_cast<std::size_t>(a)],
                  box.hi[static_cast<std::size_t>(a)]);
    out << buf;
  }
}

// Writes through `path`.tmp and renames it into place.
template <class F>
void write_file(const std::string& path, const char* what, F&& fill) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw std::runtime_error(path + ": cannot write " + what);
    fill(out);
    out.flush();
    if (!out) throw std::runtime_error(path + ": write failed (disk full?)");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::runtime_error(path + ": cannot rename temporary file into place");
}

}  // namespace

void write_dump(std::ostream& out, const core::Particles& p, const core::Box& box,
                std::int64_t timestep, const std::vector<ExtraColumn>& extra) {
  const std::size_t n = p.size();
  for (const auto& e : extra)
    if (e.values.size() != n)
      throw std::invalid_argument("write_dump: column '" + e.name + "' has " +
                                  std::to_string(e.values.size()) + " values for " +
                                  std::to_string(n) + " particles");
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
  write_header(out, "NUMBER OF ATOMS", n, box, timestep);
  out << "ITEM: ATOMS id type x y z vx vy vz omegax omegay omegaz radius mass fx fy fz tqx tqy "
         "tqz";
  for (const auto& e : extra) out << ' ' << e.name;
  out << "\n";
  char buf[640];
  for (std::size_t k : order) {
    std::snprintf(buf, sizeof buf,
                  "%lld %d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g "
                  "%.17g %.17g %.17g %.17g %.17g %.17g",
                  static_cast<long long>(p.id[k]), p.type[k], p.x[k], p.y[k], p.z[k], p.vx[k],
                  p.vy[k], p.vz[k], p.wx[k], p.wy[k], p.wz[k], p.radius[k], p.mass[k], p.fx[k],
                  p.fy[k], p.fz[k], p.tx[k], p.ty[k], p.tz[k]);
    out << buf;
    for (const auto& e : extra) {
      std::snprintf(buf, sizeof buf, " %.17g", e.values[k]);
      out << buf;
    }
    out << '\n';
  }
}

void write_dump_file(const std::string& path, const core::Particles& p, const core::Box& box,
                     std::int64_t timestep, const std::vector<ExtraColumn>& extra) {
  write_file(path, "dump file",
             [&](std::ostream& out) { write_dump(out, p, box, timestep, extra); });
}

void write_contact_dump(std::ostream& out, const core::Particles& p,
                        const std::vector<core::Contact>& contacts, const core::Box& box,
                        std::int64_t timestep) {
  std::size_t n = 0;
  for (const auto& c : contacts) n += c.j >= 0;
  write_header(out, "NUMBER OF ENTRIES", n, box, timestep);
  out << "ITEM: ENTRIES patom1 patom2 dist fx fy fz p1 p2 p3 p4\n";
  char buf[512];
  for (const auto& c : contacts) {
    if (c.j < 0) continue;
    const auto i = static_cast<std::size_t>(c.i), j = static_cast<std::size_t>(c.j);
    // |r_i - r_j| from the positions as the force loop computes it (bitwise its r)
    const double dist =
        std::sqrt(core::pair_separation(box, p.x[i], p.y[i], p.z[i], p.x[j], p.y[j], p.z[j]).rsq);
    std::snprintf(buf, sizeof buf, "%lld %lld %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n",
                  static_cast<long long>(p.id[i]), static_cast<long long>(p.id[j]), dist, c.fnx,
                  c.fny, c.fnz, c.ftx, c.fty, c.ftz,
                  std::sqrt(c.ftx * c.ftx + c.fty * c.fty + c.ftz * c.ftz));
    out << buf;
  }
}

void write_contact_dump_file(const std::string& path, const core::Particles& p,
                             const std::vector<core::Contact>& contacts, const core::Box& box,
                             std::int64_t timestep) {
  write_file(path, "contact dump",
             [&](std::ostream& out) { write_contact_dump(out, p, contacts, box, timestep); });
}

}  // namespace forceline::interop
