#include "closure/output.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "io/hdf5_file.hpp"

namespace forceline::closure {

namespace {

namespace fs = std::filesystem;
using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

const char* conventions =
    "stress compression positive; z is the depth below the free surface (a pile's apex plane), "
    "pointing down; x is the lateral coordinate (r from the axis when axisymmetric); sigma_xz "
    "is the tensor component of eq. 2.5a, sigma_xz = u sigma_zz - d(D sigma_zz)/dx; wall shear "
    "is positive when the wall carries weight (+sigma_xz on the right/outer wall, -sigma_xz on "
    "the left/inner wall); base sigma_xz > 0 when the base pushes the grains towards -x (inwards "
    "for r); loads are whole (x 2 pi) when axisymmetric, per unit thickness d_p when Cartesian";

std::string temp_name(const fs::path& final_path) {
  std::string leaf = ".";  // appended piecewise: GCC 12 warns falsely on "." + string
  leaf += final_path.filename().string();
  leaf += ".tmp.";
  leaf += std::to_string(::getpid());
  return (final_path.parent_path() / leaf).string();
}

std::string num(double v) {
  if (std::isnan(v)) return "nan";
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

std::vector<double> values(const Eigen::VectorXd& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

// Row-major, as the rows x cols dataset stores it.
std::vector<double> values(const Eigen::MatrixXd& m) {
  const RowMajor r = m;
  return std::vector<double>(r.data(), r.data() + r.size());
}

// closure.h5 keeps its ASCII, null-terminated strings (io::h5::Text::ascii).
void write(io::h5::Group& g, const std::string& name, const Eigen::VectorXd& v,
           const std::string& units) {
  g.write(name, values(v));
  g.set_attribute_of(name, "units", units, io::h5::Text::ascii);
}
void write(io::h5::Group& g, const std::string& name, const Eigen::MatrixXd& m,
           const std::string& units) {
  g.write(name, values(m), static_cast<std::size_t>(m.cols()));
  g.set_attribute_of(name, "units", units, io::h5::Text::ascii);
}

void write_hdf5(const std::string& path, const Solution& s, const ClosureConfig& c,
                const std::string& provenance) {
  io::h5::Lock lock;
  io::h5::File f = io::h5::File::create(path);
  io::h5::Group& root = f.root();
  const Problem& p = c.problem;
  const Eigen::Index last = s.levels() - 1;
  const Eigen::VectorXd z = Eigen::Map<const Eigen::VectorXd>(s.z.data(), s.levels());
  write(root, "z", z, "d_p (depth below the free surface)");
  write(root, "x_centres", s.x_centres, "d_p");
  write(root, "x_faces", s.x_faces, "d_p");
  write(root, "sigma_zz", s.sigma_zz, "m_p g / d_p^2");
  write(root, "sigma_xz", s.sigma_xz, "m_p g / d_p^2 (on x_faces)");
  Eigen::MatrixXd centres(s.levels(), s.sigma_zz.cols());
  for (Eigen::Index l = 0; l < s.levels(); ++l) centres.row(l) = s.sigma_xz_centres(l).transpose();
  write(root, "sigma_xz_centres", centres, "m_p g / d_p^2");
  write(root, "area", Eigen::VectorXd(s.area * s.azimuthal_factor),
        "d_p^2 (Cartesian: d_p per unit thickness)");
  write(root, "load", s.load, "m_p g (Cartesian: per unit thickness d_p)");
  write(root, "mean_sigma_zz", s.mean_sigma_zz, "m_p g / d_p^2");
  write(root, "wall_shear_left", s.wall_shear_left, "m_p g / d_p^2, carried weight positive");
  write(root, "wall_shear_right", s.wall_shear_right, "m_p g / d_p^2, carried weight positive");
  io::h5::Group base = root.create_group("base");
  write(base, "x", Eigen::VectorXd(s.x_centres.row(last).transpose()), "d_p");
  write(base, "sigma_zz", Eigen::VectorXd(s.sigma_zz.row(last).transpose()), "m_p g / d_p^2");
  write(base, "sigma_xz", Eigen::VectorXd(s.sigma_xz_centres(last)), "m_p g / d_p^2");
  const auto text = [&](const char* name, const std::string& value) {
    root.set_attribute(name, value, io::h5::Text::ascii);
  };
  text("name", c.name);
  text("description", c.description);
  text("config", c.source_text);
  text("provenance", provenance);
  text("conventions", conventions);
  text("scheme",
       s.scheme + ", Scharfetter-Gummel fluxes, startup_steps " + std::to_string(p.startup_steps));
  text("coordinates", s.coordinates == Coordinates::axisymmetric ? "axisymmetric" : "cartesian");
  text("geometry", to_string(p.geometry.kind));
  text("drift", p.drift.description());
  text("diffusivity", p.diffusivity.description());
  root.set_attribute("rho_g", p.rho_g);
  root.set_attribute("depth", p.geometry.depth);
  root.set_attribute("radius", p.geometry.radius);
  root.set_attribute("lateral_cells", static_cast<double>(p.lateral_cells));
  root.set_attribute("depth_steps", static_cast<double>(p.depth_steps));
  root.set_attribute("weight", s.weight);
  root.set_attribute("initial_load", s.initial_load);
  root.set_attribute("base_load", s.base_load);
  root.set_attribute("wall_load_left", s.wall_load_left);
  root.set_attribute("wall_load_right", s.wall_load_right);
  root.set_attribute("balance_error", s.balance_error());
  root.set_attribute("min_sigma_zz", s.min_sigma_zz);
  f.close();
}

void write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw std::runtime_error("cannot create " + path);
  out << text;
  out.close();
  if (!out) throw std::runtime_error("cannot write " + path);
}

}  // namespace

std::vector<std::string> write_outputs(const Solution& s, const ClosureConfig& c,
                                       const std::string& directory,
                                       const std::string& provenance) {
  const fs::path dir(directory);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir)) throw std::runtime_error("cannot create output folder " + directory);
  std::vector<std::pair<std::string, std::string>> files;  // (temporary, final)
  auto add = [&](const std::string& leaf) {
    const fs::path final_path = dir / leaf;
    files.emplace_back(temp_name(final_path), final_path.string());
    return files.back().first;
  };
  try {
    if (c.output.hdf5) write_hdf5(add(c.name + ".h5"), s, c, provenance);
    if (c.output.csv) {
      const Eigen::Index last = s.levels() - 1;
      const Eigen::VectorXd bxz = s.sigma_xz_centres(last);
      std::ostringstream base, depth, summary;
      base << "x,sigma_zz,sigma_xz\n";
      for (Eigen::Index j = 0; j < s.sigma_zz.cols(); ++j)
        base << num(s.x_centres(last, j)) << ',' << num(s.sigma_zz(last, j)) << ',' << num(bxz[j])
             << '\n';
      write_file(add(c.name + "_base.csv"), base.str());
      depth << "z,area,load,mean_sigma_zz,wall_shear_left,wall_shear_right\n";
      for (Eigen::Index l = 0; l < s.levels(); ++l)
        depth << num(s.z[l]) << ',' << num(s.area[l] * s.azimuthal_factor) << ',' << num(s.load[l])
              << ',' << num(s.mean_sigma_zz[l]) << ',' << num(s.wall_shear_left[l]) << ','
              << num(s.wall_shear_right[l]) << '\n';
      write_file(add(c.name + "_depth.csv"), depth.str());
      summary << "key,value\n"
              << "weight," << num(s.weight) << "\ninitial_load," << num(s.initial_load)
              << "\nbase_load," << num(s.base_load) << "\nwall_load_left," << num(s.wall_load_left)
              << "\nwall_load_right," << num(s.wall_load_right) << "\nbalance_error,"
              << num(s.balance_error()) << "\nmin_sigma_zz," << num(s.min_sigma_zz) << "\nrho_g,"
              << num(c.problem.rho_g) << "\ndepth," << num(c.problem.geometry.depth) << "\n";
      write_file(add(c.name + "_summary.csv"), summary.str());
      if (c.output.csv_field) {
        std::ostringstream field;
        field << "z,x,sigma_zz,sigma_xz\n";
        for (Eigen::Index l = 0; l < s.levels(); ++l) {
          const Eigen::VectorXd xz = s.sigma_xz_centres(l);
          for (Eigen::Index j = 0; j < s.sigma_zz.cols(); ++j)
            field << num(s.z[l]) << ',' << num(s.x_centres(l, j)) << ',' << num(s.sigma_zz(l, j))
                  << ',' << num(xz[j]) << '\n';
        }
        write_file(add(c.name + "_field.csv"), field.str());
      }
    }
  } catch (...) {
    for (const auto& f : files) fs::remove(f.first, ec);
    throw;
  }
  std::vector<std::string> written;
  for (const auto& f : files) {
    fs::rename(f.first, f.second);
    written.push_back(f.second);
  }
  return written;
}

}  // namespace forceline::closure
