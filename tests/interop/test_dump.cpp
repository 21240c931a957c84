// LAMMPS dump custom I/O: 17 significant digits round-trip doubles exactly.
#include <doctest/doctest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core_support.hpp"
#include "interop/lammps_dump.hpp"

using namespace forceline;

TEST_CASE("dump written and read back is bitwise the same state") {
  core::Particles p = test::lattice_cluster(4, 3, 2, 1.3, 0.7, 3);
  p.flags[2] = core::kFrozen;
  p.type[2] = 2;
  p.wx[1] = 0.123456789012345678;
  core::Box box;
  box.lo = {-1.5, -2, 0};
  box.hi = {6, 5, 9.25};
  box.periodic = {true, false, false};
  const auto path = std::filesystem::temp_directory_path() / "forceline_dump_test.dump";
  interop::write_dump_file(path.string(), p, box, 42);
  const auto frames = interop::read_dump(path.string());
  REQUIRE(frames.size() == 1);
  CHECK(frames[0].timestep == 42);
  CHECK(frames[0].box.periodic[0]);
  CHECK(!frames[0].box.periodic[1]);
  CHECK(frames[0].box.hi[2] == 9.25);
  const core::Particles q = interop::particles_from_frame(frames[0], path.string(), {2});
  REQUIRE(q.size() == p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    CHECK(q.id[i] == p.id[i]);
    CHECK(q.x[i] == p.x[i]);
    CHECK(q.vz[i] == p.vz[i]);
    CHECK(q.wx[i] == p.wx[i]);
    CHECK(q.radius[i] == p.radius[i]);
    CHECK(q.mass[i] == p.mass[i]);
    CHECK(q.frozen(i) == (p.type[i] == 2));
  }
  std::filesystem::remove(path);
}

TEST_CASE("a truncated dump is rejected with the file and line") {
  const auto path = std::filesystem::temp_directory_path() / "forceline_trunc.dump";
  {
    std::ofstream o(path);
    o << "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS pp pp ff\n0 1\n0 1\n0 1\n"
         "ITEM: ATOMS id x y z radius\n1 0 0 0 0.5\n2 0.5 0.5 0.5 0.5\n";
  }
  try {
    interop::read_dump(path.string());
    FAIL("no error");
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    CHECK(m.find(path.string()) != std::string::npos);
    CHECK(m.find("truncated") != std::string::npos);
  }
  std::filesystem::remove(path);
}
