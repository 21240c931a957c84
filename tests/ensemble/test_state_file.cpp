// HDF5 states and checkpoints: a checkpoint taken mid-deposition continues bitwise; damaged,
// truncated, foreign and newer files are rejected naming the file and the problem; h5py
// reads a state with nothing but the schema of docs/FORMATS.md.
#include <cstdlib>
#include <cstring>

#include "ensemble/ensemble_runner.hpp"
#include "ensemble/experiment.hpp"
#include "ensemble/hdf5_file.hpp"
#include "ensemble/state_file.hpp"
#include "ensemble_support.hpp"

using namespace forceline;
namespace fs = std::filesystem;

namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// XORs one byte of a file at `offset`.
void flip_byte(const std::string& path, std::uint64_t offset) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekg(static_cast<std::streamoff>(offset));
  char c = 0;
  f.read(&c, 1);
  c = static_cast<char>(c ^ 0x5a);
  f.seekp(static_cast<std::streamoff>(offset));
  f.write(&c, 1);
}

// The middle byte of the first stored chunk of dataset `name`: payload, not metadata.
std::uint64_t payload_offset(const std::string& file, const std::string& group,
                             const std::string& name) {
  ensemble::h5::File f = ensemble::h5::File::open(file);
  const auto chunks = f.root().group(group).storage(name);
  REQUIRE(!chunks.empty());
  return chunks.front().first + chunks.front().second / 2;
}

struct Tiny {
  ensemble::Experiment e = ensemble::read_experiment(test::tiny_box(), "tiny_box.json");
};

// A final state of realisation 0 of the tiny box, with its contacts.
ensemble::ParticleState tiny_state(const ensemble::Experiment& e) {
  ensemble::RealisationRunner r(e, 0);
  const auto res = r.run();
  REQUIRE(res.is_static);
  r.simulation().evaluate_contacts();
  auto s = ensemble::capture_state(r.simulation(), e.planar);
  s.provenance.experiment = e.source;
  s.provenance.seed = r.seed();
  s.is_static = true;
  s.message = res.message;
  s.record.retained = res.retained;
  return s;
}

}  // namespace

TEST_CASE(
    "a checkpoint written to HDF5 mid-deposition continues bitwise to the same static state") {
  Tiny t;
  const std::string dir = test::scratch("ckpt_roundtrip");
  const std::string path = dir + "/checkpoint.h5";
  // uninterrupted
  ensemble::RealisationRunner a(t.e, 2);
  a.run();
  // stopped at the 60th check point (still depositing: the third fill comes later), saved,
  // read back, continued
  ensemble::RealisationRunner b(t.e, 2);
  int checks = 0;
  b.run([&](const ensemble::RealisationRunner& r) {
    if (++checks < 60) return true;
    ensemble::Provenance p;
    p.experiment = t.e.source;
    p.seed = r.seed();
    p.realisation = 2;
    ensemble::write_checkpoint(path, ensemble::make_checkpoint(r, p, 1.5));
    return false;
  });
  REQUIRE(checks == 60);
  ensemble::Checkpoint c = ensemble::read_checkpoint(path);
  CHECK(c.dynamic.step > 0);
  CHECK(c.depositor.inserted < test::kTinyCount);  // resumed while depositing
  CHECK(c.wall_seconds == 1.5);
  CHECK(c.provenance.realisation == 2);
  CHECK(c.provenance.experiment == t.e.source);
  core::Simulation sim(t.e.model, std::move(c.particles), c.dynamic);
  core::Depositor dep(t.e.deposition, c.provenance.seed);
  dep.restore(c.depositor.inserted, c.depositor.fills, c.depositor.next_id, c.depositor.last_time,
              c.depositor.rng);
  ensemble::RealisationRunner resumed(t.e, 2, std::move(sim), std::move(dep), c.progress);
  const auto res = resumed.run();
  CHECK(res.is_static);
  const auto& pa = a.simulation().particles();
  const auto& pb = resumed.simulation().particles();
  REQUIRE(pa.size() == pb.size());
  CHECK(a.simulation().step_count() == resumed.simulation().step_count());
  pa.for_each_field([&](const char* name, const auto& v, bool) {
    pb.for_each_field([&](const char* other, const auto& w, bool) {
      if constexpr (std::is_same_v<decltype(v), decltype(w)>)
        if (std::strcmp(name, other) == 0) {
          INFO("field " << name);
          CHECK(test::same_bits(v, w));
        }
    });
  });
}

TEST_CASE("a state round-trips through HDF5 with its contact network, walls and provenance") {
  Tiny t;
  const std::string dir = test::scratch("state_roundtrip");
  auto s = tiny_state(t.e);
  s.record.packing_fraction = 0.81;
  s.record.coordination = 3.25;
  REQUIRE(!s.contacts.empty());
  const std::string path = dir + "/state.h5";
  ensemble::write_state(path, s);
  ensemble::write_xdmf(dir + "/state.xdmf", path, s);
  const auto r = ensemble::read_state(path);
  CHECK(r.provenance.experiment == t.e.source);
  CHECK(r.provenance.seed == s.provenance.seed);
  CHECK(r.provenance.code_version == ensemble::code_version());
  CHECK(r.is_static);
  CHECK(r.message == s.message);
  CHECK(r.record.packing_fraction == 0.81);
  CHECK(r.record.coordination == 3.25);
  CHECK(test::same_bits(r.particles.x, s.particles.x));
  CHECK(test::same_bits(r.particles.id, s.particles.id));
  CHECK(test::same_bits(r.particles.flags, s.particles.flags));
  REQUIRE(r.contacts.size() == s.contacts.size());
  std::size_t wall_contacts = 0;
  for (std::size_t k = 0; k < r.contacts.size(); ++k) {
    CHECK(r.contacts[k].i == s.contacts[k].i);
    CHECK(r.contacts[k].j == s.contacts[k].j);
    CHECK(r.contacts[k].wall == (s.contacts[k].j < 0 ? s.contacts[k].wall : -1));
    CHECK(r.contacts[k].fnz == s.contacts[k].fnz);
    CHECK(r.contacts[k].ftx == s.contacts[k].ftx);
    CHECK(r.contacts[k].overlap == s.contacts[k].overlap);
    wall_contacts += r.contacts[k].j < 0;
  }
  CHECK(wall_contacts > 0);  // the floor carries the pile
  REQUIRE(r.walls.size() == 3);
  CHECK(r.walls[0].name == "floor");
  CHECK(r.wall_forces[0][2] == s.wall_forces[0][2]);
  CHECK(r.wall_forces[0][2] > 0);
  // the XDMF sidecar points ParaView at the datasets
  const std::string x = test::read_text(dir + "/state.xdmf");
  CHECK(contains(x, "state.h5:/particles/x"));
  CHECK(contains(x, "NumberOfElements=\"" + std::to_string(s.particles.size()) + "\""));
  CHECK(contains(x, "Name=\"radius\""));
}

TEST_CASE(
    "damaged, truncated, foreign and newer files are rejected naming the file and the problem") {
  Tiny t;
  const std::string dir = test::scratch("state_damage");
  const auto s = tiny_state(t.e);
  const std::string good = dir + "/state.h5";
  ensemble::write_state(good, s);
  const auto size = fs::file_size(good);

  SUBCASE("a flipped byte in a dataset's payload fails the Fletcher32 checksum") {
    const std::string bad = dir + "/flipped.h5";
    fs::copy_file(good, bad);
    flip_byte(bad, payload_offset(bad, "particles", "vz"));
    const auto m = error_of([&] { ensemble::read_state(bad); });
    MESSAGE(m);
    CHECK(contains(m, bad));
    CHECK(contains(m, "/particles/vz"));
    CHECK(contains(m, "checksum"));
    // the header alone is intact: what a summary reads still works
    CHECK(error_of([&] { ensemble::read_state_header(bad); }).empty());
  }
  SUBCASE("a flipped byte in the metadata (an attribute) fails the header checksum") {
    const std::string bad = dir + "/flipped_meta.h5";
    fs::copy_file(good, bad);
    const std::string bytes = test::read_text(bad);
    const auto at = bytes.find("tiny_box");  // inside the experiment attribute
    REQUIRE(at != std::string::npos);
    flip_byte(bad, at + 2);
    const auto m = error_of([&] { ensemble::read_state(bad); });
    MESSAGE(m);
    CHECK(contains(m, bad));
    CHECK(contains(m, "checksum"));
  }
  SUBCASE("a truncated file") {
    const std::string bad = dir + "/truncated.h5";
    fs::copy_file(good, bad);
    fs::resize_file(bad, size / 2);
    const auto m = error_of([&] { ensemble::read_state(bad); });
    MESSAGE(m);
    CHECK(contains(m, bad));
    CHECK(contains(m, "truncated"));
  }
  SUBCASE("a file that is not HDF5 at all") {
    const std::string bad = dir + "/text.h5";
    std::ofstream(bad) << "x y z\n1 2 3\n";
    const auto m = error_of([&] { ensemble::read_state(bad); });
    CHECK(contains(m, bad));
    CHECK(contains(m, "not a readable HDF5 file"));
    CHECK(contains(error_of([&] { ensemble::read_state(dir + "/missing.h5"); }), "missing"));
  }
  SUBCASE("an HDF5 file from another program") {
    const std::string bad = dir + "/foreign.h5";
    {
      auto f = ensemble::h5::File::create(bad);
      f.root().write("data", std::vector<double>{1, 2, 3});
      f.close();
    }
    const auto m = error_of([&] { ensemble::read_state(bad); });
    CHECK(contains(m, bad));
    CHECK(contains(m, "not a forceline file"));
    // a checkpoint is not a state
    CHECK(contains(error_of([&] { ensemble::read_checkpoint(good); }),
                   "is a 'forceline-state' file, expected 'forceline-checkpoint'"));
  }
  SUBCASE("a newer schema version") {
    const std::string bad = dir + "/newer.h5";
    fs::copy_file(good, bad);
    {
      auto f = ensemble::h5::File::open(bad, true);
      f.root().set_attribute("schema_version", std::int64_t{ensemble::kSchemaVersion + 1});
      f.close();
    }
    const auto m = error_of([&] { ensemble::read_state(bad); });
    CHECK(contains(m, bad));
    CHECK(contains(m, "is newer than this forceline's"));
  }
  SUBCASE("a missing dataset, and datasets of inconsistent lengths") {
    const std::string bad = dir + "/missing_ds.h5";
    fs::copy_file(good, bad);
    {
      auto f = ensemble::h5::File::open(bad, true);
      auto p = f.root().group("particles");
      p.remove("wy");
      auto c = f.root().group("contacts");
      c.remove("overlap");
      c.write("overlap", std::vector<double>{0.1});
      f.close();
    }
    const auto m = error_of([&] { ensemble::read_state(bad); });
    CHECK(contains(m, bad + ": /particles/wy: missing dataset"));
    {
      auto f = ensemble::h5::File::open(bad, true);
      f.root().group("particles").write("wy", std::vector<double>(s.particles.size(), 0.0));
      f.close();
    }
    CHECK(contains(error_of([&] { ensemble::read_state(bad); }),
                   "contact datasets of different lengths"));
  }
  SUBCASE("a dataset of the wrong type") {
    const std::string bad = dir + "/wrong_type.h5";
    fs::copy_file(good, bad);
    {
      auto f = ensemble::h5::File::open(bad, true);
      auto p = f.root().group("particles");
      p.remove("id");
      p.write("id", std::vector<double>(s.particles.size(), 1.0));
      f.close();
    }
    CHECK(contains(error_of([&] { ensemble::read_state(bad); }),
                   "/particles/id: expected int64 elements"));
  }
}

TEST_CASE("h5py reads a state with the documented schema") {
  // python3-h5py is Debian's, so the pyenv python3 on PATH may lack it: try both
  std::string python;
  for (const char* py : {"python3", "/usr/bin/python3"})
    if (std::system((std::string(py) + " -c 'import h5py' > /dev/null 2>&1").c_str()) == 0) {
      python = py;
      break;
    }
  if (python.empty()) {
    const char* req = std::getenv("FORCELINE_REQUIRE_H5PY");
    if (req && std::string(req) == "1")
      FAIL("h5py is required (FORCELINE_REQUIRE_H5PY=1) but cannot be imported");
    MESSAGE(
        "SKIPPED: h5py not installed (python3-h5py); set FORCELINE_REQUIRE_H5PY=1 to make this a "
        "failure");
    return;
  }
  Tiny t;
  const std::string dir = test::scratch("h5py");
  const auto s = tiny_state(t.e);
  ensemble::write_state(dir + "/state.h5", s);
  const std::string script = dir + "/read.py";
  std::ofstream(script) << R"(import sys, json, h5py
def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)
f = h5py.File(sys.argv[1], 'r')
assert text(f.attrs['format']) == 'forceline-state', f.attrs['format']
assert int(f.attrs['schema_version']) == 1
e = json.loads(text(f.attrs['experiment']))
assert e['name'] == 'tiny_box'
assert 'd_p' in text(f.attrs['units'])
n = f['particles/x'].shape[0]
for name in ['x', 'y', 'z', 'vx', 'vy', 'vz', 'radius', 'mass', 'id', 'flags', 'fx']:
    assert f['particles/' + name].shape == (n,), name
    assert f['particles/' + name].fletcher32, name
m = f['contacts/i_id'].shape[0]
assert m > 0
assert f['contacts/fn'].shape == (m, 3) and f['contacts/ft'].shape == (m, 3) and f['contacts/normal'].shape == (m, 3)
ids = set(int(i) for i in f['particles/id'][:])
walls = json.loads(text(f['walls'].attrs['names']))
assert walls == ['floor', 'left', 'right']
for i, j, w in zip(f['contacts/i_id'][:], f['contacts/j_id'][:], f['contacts/wall'][:]):
    assert int(i) in ids
    assert (int(j) == -1 and 0 <= int(w) < len(walls)) or (int(j) in ids and int(w) == -1)
assert f['walls/force'].shape == (3, 3) and f['walls/force'][0, 2] > 0
print('h5py ok', n, 'particles', m, 'contacts')
)";
  const std::string out = dir + "/py.txt";
  const int rc =
      std::system((python + " " + script + " " + dir + "/state.h5 > " + out + " 2>&1").c_str());
  INFO(test::read_text(out));
  CHECK(rc == 0);
  CHECK(contains(test::read_text(out), "h5py ok"));
}

TEST_CASE("shards partition the realisations round-robin") {
  using ensemble::shard_realisations;
  CHECK(shard_realisations(7, 1, 3) == std::vector<std::int64_t>{0, 3, 6});
  CHECK(shard_realisations(7, 3, 3) == std::vector<std::int64_t>{2, 5});
  CHECK(shard_realisations(2, 1, 1) == std::vector<std::int64_t>{0, 1});
  CHECK_THROWS_AS(shard_realisations(4, 0, 2), std::invalid_argument);
  CHECK_THROWS_AS(shard_realisations(4, 3, 2), std::invalid_argument);
}
