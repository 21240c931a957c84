#include "closure/output.hpp"

#include <hdf5.h>

#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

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

class H5File {
 public:
  explicit H5File(const std::string& path) {
    id_ = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (id_ < 0) throw std::runtime_error("cannot create HDF5 file " + path);
  }
  ~H5File() {
    if (id_ >= 0) H5Fclose(id_);
  }
  H5File(const H5File&) = delete;
  H5File& operator=(const H5File&) = delete;
  void close() {
    if (id_ >= 0 && H5Fclose(id_) < 0) throw std::runtime_error("HDF5 close failed");
    id_ = -1;
  }
  hid_t id() const { return id_; }

  void group(const std::string& name) {
    const hid_t g = H5Gcreate2(id_, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    if (g < 0) throw std::runtime_error("HDF5: cannot create group " + name);
    H5Gclose(g);
  }
  void dataset(const std::string& name, const double* data, std::initializer_list<hsize_t> dims,
               const std::string& units) {
    std::vector<hsize_t> d(dims);
    const hid_t space = H5Screate_simple(static_cast<int>(d.size()), d.data(), nullptr);
    const hid_t set =
        H5Dcreate2(id_, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    if (set < 0) {
      H5Sclose(space);
      throw std::runtime_error("HDF5: cannot create dataset " + name);
    }
    const herr_t st = H5Dwrite(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
    if (!units.empty()) attribute(set, "units", units);
    H5Dclose(set);
    H5Sclose(space);
    if (st < 0) throw std::runtime_error("HDF5: cannot write dataset " + name);
  }
  void vector(const std::string& name, const Eigen::VectorXd& v, const std::string& units) {
    dataset(name, v.data(), {static_cast<hsize_t>(v.size())}, units);
  }
  void matrix(const std::string& name, const Eigen::MatrixXd& m, const std::string& units) {
    const RowMajor r = m;
    dataset(name, r.data(), {static_cast<hsize_t>(r.rows()), static_cast<hsize_t>(r.cols())},
            units);
  }
  static void attribute(hid_t obj, const std::string& name, const std::string& value) {
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, std::max<std::size_t>(1, value.size()));
    H5Tset_strpad(type, H5T_STR_NULLTERM);
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t a = H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
    const herr_t st = a >= 0 ? H5Awrite(a, type, value.c_str()) : -1;
    if (a >= 0) H5Aclose(a);
    H5Sclose(space);
    H5Tclose(type);
    if (st < 0) throw std::runtime_error("HDF5: cannot write attribute " + name);
  }
  static void attribute(hid_t obj, const std::string& name, double value) {
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t a = H5Acreate2(obj, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT);
    const herr_t st = a >= 0 ? H5Awrite(a, H5T_NATIVE_DOUBLE, &value) : -1;
    if (a >= 0) H5Aclose(a);
    H5Sclose(space);
    if (st < 0) throw std::runtime_error("HDF5: cannot write attribute " + name);
  }

 private:
  hid_t id_ = -1;
};

std::string num(double v) {
  if (std::isnan(v)) return "nan";
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

void write_hdf5(const std::string& path, const Solution& s, const ClosureConfig& c,
                const std::string& provenance) {
  H5File f(path);
  const Problem& p = c.problem;
  const Eigen::Index last = s.levels() - 1;
  const Eigen::VectorXd z = Eigen::Map<const Eigen::VectorXd>(s.z.data(), s.levels());
  f.vector("/z", z, "d_p (depth below the free surface)");
  f.matrix("/x_centres", s.x_centres, "d_p");
  f.matrix("/x_faces", s.x_faces, "d_p");
  f.matrix("/sigma_zz", s.sigma_zz, "m_p g / d_p^2");
  f.matrix("/sigma_xz", s.sigma_xz, "m_p g / d_p^2 (on x_faces)");
  Eigen::MatrixXd centres(s.levels(), s.sigma_zz.cols());
  for (Eigen::Index l = 0; l < s.levels(); ++l) centres.row(l) = s.sigma_xz_centres(l).transpose();
  f.matrix("/sigma_xz_centres", centres, "m_p g / d_p^2");
  f.vector("/area", s.area * s.azimuthal_factor, "d_p^2 (Cartesian: d_p per unit thickness)");
  f.vector("/load", s.load, "m_p g (Cartesian: per unit thickness d_p)");
  f.vector("/mean_sigma_zz", s.mean_sigma_zz, "m_p g / d_p^2");
  f.vector("/wall_shear_left", s.wall_shear_left, "m_p g / d_p^2, carried weight positive");
  f.vector("/wall_shear_right", s.wall_shear_right, "m_p g / d_p^2, carried weight positive");
  f.group("/base");
  f.vector("/base/x", s.x_centres.row(last).transpose(), "d_p");
  f.vector("/base/sigma_zz", s.sigma_zz.row(last).transpose(), "m_p g / d_p^2");
  f.vector("/base/sigma_xz", s.sigma_xz_centres(last), "m_p g / d_p^2");
  const hid_t root = f.id();
  H5File::attribute(root, "name", c.name);
  H5File::attribute(root, "description", c.description);
  H5File::attribute(root, "config", c.source_text);
  H5File::attribute(root, "provenance", provenance);
  H5File::attribute(root, "conventions", conventions);
  H5File::attribute(
      root, "scheme",
      s.scheme + ", Scharfetter-Gummel fluxes, startup_steps " + std::to_string(p.startup_steps));
  H5File::attribute(root, "coordinates",
                    s.coordinates == Coordinates::axisymmetric ? "axisymmetric" : "cartesian");
  H5File::attribute(root, "geometry", p.geometry.kind);
  H5File::attribute(root, "drift", p.drift.description());
  H5File::attribute(root, "diffusivity", p.diffusivity.description());
  H5File::attribute(root, "rho_g", p.rho_g);
  H5File::attribute(root, "depth", p.geometry.depth);
  H5File::attribute(root, "radius", p.geometry.radius);
  H5File::attribute(root, "lateral_cells", static_cast<double>(p.lateral_cells));
  H5File::attribute(root, "depth_steps", static_cast<double>(p.depth_steps));
  H5File::attribute(root, "weight", s.weight);
  H5File::attribute(root, "initial_load", s.initial_load);
  H5File::attribute(root, "base_load", s.base_load);
  H5File::attribute(root, "wall_load_left", s.wall_load_left);
  H5File::attribute(root, "wall_load_right", s.wall_load_right);
  H5File::attribute(root, "balance_error", s.balance_error());
  H5File::attribute(root, "min_sigma_zz", s.min_sigma_zz);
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

void write_text_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = temp_name(path);
  try {
    write_file(tmp, text);
    fs::rename(tmp, path);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
}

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
