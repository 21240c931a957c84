// forceline::io's HDF5 file on its own: string attributes of both types, on a group and on a
// dataset, read back.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "io/hdf5_file.hpp"

using namespace forceline;

namespace {

std::string scratch(const std::string& name) {
  const auto dir = std::filesystem::path(FORCELINE_BINARY_DIR) / "test_scratch" / "io";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

}  // namespace

TEST_CASE("HDF5: string attributes of both types, on the group and on a dataset") {
  const std::string path = scratch("attributes.h5");
  {
    io::h5::Lock lock;
    io::h5::File f = io::h5::File::create(path);
    f.root().write("x", std::vector<double>{1, 2, 3});
    f.root().set_attribute("utf8", std::string("d_p \u00b2"));
    f.root().set_attribute("ascii", std::string("m_p g"), io::h5::Text::ascii);
    f.root().set_attribute("empty", std::string(), io::h5::Text::ascii);
    f.root().set_attribute_of("x", "units", "d_p", io::h5::Text::ascii);
    CHECK_THROWS_AS(f.root().set_attribute_of("y", "units", "d_p"), io::h5::Error);
    f.close();
  }
  io::h5::Lock lock;
  const io::h5::File f = io::h5::File::open(path);
  CHECK(f.root().string_attribute("utf8") == "d_p \u00b2");
  CHECK(f.root().string_attribute("ascii") == "m_p g");
  CHECK(f.root().string_attribute("empty").empty());
  CHECK(f.root().read<double>("x") == std::vector<double>{1, 2, 3});
}
